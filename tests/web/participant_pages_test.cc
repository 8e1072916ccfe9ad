// The participant pages as a participant sees them, at the sizes of real screens (the viewport
// exactly 1280x720, 1366x768, and a 390x844 phone with touch): every step kind on one screen, the
// videos named by the layout shown, answer controls that cannot be confused, a replay button
// reachable with the keyboard, response times that survive a reload, and the page's events
// stored. Screenshots of every step at every size go to SCALESTUDY_SCREENSHOT_DIR.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <set>

#include "../server/api_client.h"
#include "browser_fixture.h"
#include "store/database.h"
#include "store/study_export.h"
#include "study/steps/query_tables.h"
#include "study/steps/step_type.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

struct Screen {
  const char* name;
  int width, height;
  bool phone;
};
constexpr Screen kScreens[] = {
    {"desktop_1280x720", 1280, 720, false},
    {"laptop_1366x768", 1366, 768, false},
    {"phone_390x844", 390, 844, true},
};

// What must be visible, without scrolling, on the first view of each kind of step: the question
// and every answer control with its Submit.
const std::map<std::string, std::vector<std::string>> kControls = {
    {"consent", {"h1", ".actions button"}},
    {"instructions", {"h1", "button.primary"}},
    {"quiz", {"h1", "fieldset input", "button[type=submit]"}},
    {"form", {"h1", "fieldset input", "button[type=submit]"}},
    {"query/scale", {"h1", ".videos video", "#sync", "#slider", "#submit"}},
    {"query/soft_choice", {"h1", ".videos video", "#sync", "button.choice"}},
    {"rating", {"h1", "figure.video video", "input[name=rating]", "button[type=submit]"}},
    {"survey", {"h1", "textarea", "button[type=submit]"}},
    {"complete", {"h1", ".code"}},
};

class ParticipantPagesTest : public BrowserTest {
 protected:
  // Shows the participant's current step in the browser and waits until it is drawn (for a
  // query: both videos have a frame).
  void ShowInBrowser(const std::string& token, const std::string& step_id) {
    browser_->Navigate(server_->url() + "/p/" + token);
    ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.step === '" +
                                  step_id + "';"));
    browser_->WaitFor(
        "return [...document.querySelectorAll('video')].every(v => v.readyState >= 2);");
  }
  // The elements of `css` whose box is not wholly inside the viewport (empty: all visible), or
  // "none" when nothing matches.
  std::string OutsideViewport(const std::string& css) {
    return browser_->Execute(
        "const all = [...document.querySelectorAll(arguments[0])];"
        "if (all.length === 0) return 'none';"
        "return all.map(e => { const r = e.getBoundingClientRect();"
        "  const inside = r.width > 0 && r.height > 0 && r.top >= 0 && r.left >= 0 &&"
        "    r.bottom <= innerHeight + 0.5 && r.right <= innerWidth + 0.5;"
        "  return inside ? '' : `${e.tagName}#${e.id}.${e.className} [${Math.round(r.left)}, "
        "${Math.round(r.top)}, ${Math.round(r.right)}, ${Math.round(r.bottom)}] in ${innerWidth}x"
        "${innerHeight}`; }).filter(s => s).join('; ');",
        json::array({css}));
  }
  std::string ShownText() { return browser_->Execute("return document.body.innerText;"); }
  // Polls `problems` until it reports none, for at most `seconds`; returns its last report (the
  // page may still be laying itself out after what the test waited for).
  std::string Settled(const std::function<std::string()>& problems, double seconds = 5) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    std::string report = problems();
    while (!report.empty() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      report = problems();
    }
    return report;
  }
  // What keeps the question's videos from being as large as the screen allows (empty: nothing):
  // the page scrolls, or the videos are narrower than the screen while the question leaves an
  // empty band below its last control.
  std::string VideoFitProblems() {
    return browser_->Execute(R"js(
      const v = document.querySelector('.videos video').getBoundingClientRect();
      const app = document.getElementById('app').getBoundingClientRect();
      const out = [], below = innerHeight - app.bottom;
      if (document.documentElement.scrollHeight > innerHeight + 0.5)
        out.push(`the page scrolls: ${document.documentElement.scrollHeight} > ${innerHeight}`);
      if (v.width < innerWidth - 1 && below > 12)
        out.push(`videos ${Math.round(v.width)} px wide in ${innerWidth}, ${Math.round(below)} px empty below`);
      return out.join('; ');
    )js");
  }
  // What is wrong with the ended videos' Replay buttons (empty: nothing): each must be shown,
  // inside its video, in a corner (within 16 px of two edges), clear of the A/B label, at
  // least 24 x 24 px (WCAG 2.5.8) and covering at most 15 % of the video.
  std::string ReplayProblems() {
    return browser_->Execute(R"js(
      const out = [];
      for (const f of document.querySelectorAll('figure.video')) {
        const side = f.dataset.side, b = f.querySelector('button.replay');
        if (!b || b.hidden) { out.push(`${side}: no Replay`); continue; }
        const r = b.getBoundingClientRect(), v = f.querySelector('video').getBoundingClientRect();
        const l = f.querySelector('.video-label').getBoundingClientRect();
        const share = (r.width * r.height) / (v.width * v.height);
        const box = (x) => `[${[x.left, x.top, x.right, x.bottom].map(Math.round)}]`;
        if (share > 0.15) out.push(`${side}: Replay covers ${Math.round(share * 100)} % of the video`);
        if (r.width < 24 || r.height < 24) out.push(`${side}: Replay smaller than 24 px: ${box(r)}`);
        const inside = r.left >= v.left - 0.5 && r.right <= v.right + 0.5 && r.top >= v.top - 0.5 &&
          r.bottom <= v.bottom + 0.5;
        const corner = Math.min(r.left - v.left, v.right - r.right) <= 16 &&
          Math.min(r.top - v.top, v.bottom - r.bottom) <= 16;
        if (!inside || !corner) out.push(`${side}: Replay ${box(r)} not in a corner of ${box(v)}`);
        if (r.left < l.right && l.left < r.right && r.top < l.bottom && l.top < r.bottom)
          out.push(`${side}: Replay over the label`);
      }
      return out.join('; ');
    )js");
  }
  // What is wrong with the page's fieldsets (empty: nothing): a legend must lie inside its box
  // (below the top border, not on it), every option inside the box, and the points of the Likert
  // questions (radio groups named in `likert`) on one row or one per row, never wrapped 2+2+1.
  std::string FieldsetProblems(const json& likert) {
    return browser_->Execute(R"js(
      const out = [], box = (x) => `[${[x.left, x.top, x.right, x.bottom].map(Math.round)}]`;
      for (const f of document.querySelectorAll('fieldset')) {
        const b = f.getBoundingClientRect(), border = parseFloat(getComputedStyle(f).borderTopWidth);
        const legend = f.querySelector('legend');
        const name = legend ? legend.textContent.slice(0, 25) : '(no legend)';
        if (legend) {
          const r = legend.getBoundingClientRect();
          if (r.top < b.top + border - 0.5) out.push(`${name}: legend ${box(r)} on the border of ${box(b)}`);
          if (r.left < b.left - 0.5 || r.right > b.right + 0.5) out.push(`${name}: legend wider than its box`);
        }
        const points = [...f.querySelectorAll('.option')].map((o) => o.getBoundingClientRect());
        if (points.some((r) => r.left < b.left - 0.5 || r.right > b.right + 0.5 || r.bottom > b.bottom + 0.5))
          out.push(`${name}: an option outside its box`);
        if (arguments[0].some((n) => f.querySelector(`input[name="${n}"]`))) {
          const rows = new Set(points.map((r) => Math.round(r.top))).size;
          if (rows !== 1 && rows !== points.length) out.push(`${name}: ${points.length} points on ${rows} rows`);
        }
      }
      return out.join('; ');
    )js",
                             json::array({likert}));
  }
};

// Item 1 and 2: at each size every step kind of the demo (and the Fetch study's preference form)
// shows its question and answer controls inside the viewport, with no sideways scrolling; on the
// phone no shown text says "left" or "right", and the protocol's {A}/{B} say "top"/"bottom".
TEST_F(ParticipantPagesTest, EveryStepFitsOneScreenInTheWordsOfItsLayout) {
  StartServer();
  for (const Screen& screen : kScreens) {
    SCOPED_TRACE(screen.name);
    browser_->EmulateViewport(screen.width, screen.height, screen.phone);
    Api api(server_->url());
    const std::string token =
        api.Post("/api/studies/demo_driver/participants", json::object()).body["token"];
    json step = api.Get("/api/participants/" + token + "/step").body;
    std::set<std::string> seen;
    bool wrong_quiz_shown = false;
    for (int guard = 0; guard < 40; ++guard) {
      const std::string shape = Shape(step);
      if (seen.insert(shape).second) {
        ShowInBrowser(token, step["id"]);
        std::string name = shape;
        std::replace(name.begin(), name.end(), '/', '_');
        Shot(std::string(screen.name) + "_" + name);
        for (const std::string& css : kControls.at(shape))
          EXPECT_EQ(OutsideViewport(css), "") << shape << ": " << css;
        EXPECT_EQ(browser_->Execute("return document.documentElement.scrollWidth <= innerWidth;"),
                  true)
            << shape << " is wider than the screen";
        EXPECT_EQ(browser_->Execute("return document.activeElement.tagName;"), "H1") << shape;
        const std::string text = ShownText();
        if (screen.phone) {
          // In the page's own regular expressions (std::regex trips GCC 12's warnings under the
          // sanitizers' -Werror build).
          EXPECT_EQ(
              browser_->Execute("return /\\b(left|right)\\b/i.test(document.body.innerText);"),
              false)
              << shape << ": " << text;
        }
        if (shape == "instructions") {
          EXPECT_NE(text.find(screen.phone ? "A (top) and B (bottom)" : "A (left) and B (right)"),
                    std::string::npos)
              << text;
        }
        if (shape.rfind("query/", 0) == 0) {
          // The title names the question and the study; the first question of a block says what
          // kind of answer this part takes.
          EXPECT_EQ(browser_->Execute("return document.title;"),
                    "Question " + std::to_string(step["query"]["index"].get<int>() + 1) + " of " +
                        std::to_string(step["query"]["count"].get<int>()) + " - " +
                        protocol_.title);
          EXPECT_EQ(browser_->Execute("return !!document.querySelector('.part-banner');"),
                    step["query"]["index"] == 0);
          // The videos are large enough to judge, stacked on the phone.
          const json boxes = browser_->Execute(
              "return [...document.querySelectorAll('.videos video')].map(v => {"
              " const r = v.getBoundingClientRect(); return [r.left, r.top, r.height]; });");
          EXPECT_GE(boxes[0][2].get<double>(), 150) << boxes;
          const int axis = screen.phone ? 1 : 0;  // B below A on the phone, else right of it
          EXPECT_GT(boxes[1][axis].get<double>(), boxes[0][axis].get<double>()) << boxes;
        }
        if (shape == "query/soft_choice") {
          // One row of three equal buttons, A first; Sync is smaller than the answers.
          const json choices = browser_->Execute(
              "return [...document.querySelectorAll('button.choice')].map(b => {"
              " const r = b.getBoundingClientRect();"
              " return [b.textContent, Math.round(r.top), Math.round(r.width), r.height]; });");
          ASSERT_EQ(choices.size(), 3u);
          EXPECT_EQ(choices[0][0], "A");
          EXPECT_EQ(choices[1][0], "About equal");
          EXPECT_EQ(choices[2][0], "B");
          for (int i = 1; i < 3; ++i) {
            EXPECT_EQ(choices[i][1], choices[0][1]) << choices;
            EXPECT_NEAR(choices[i][2].get<double>(), choices[0][2].get<double>(), 1) << choices;
          }
          EXPECT_LT(browser_
                        ->Execute("return document.getElementById('sync')"
                                  ".getBoundingClientRect().height;")
                        .get<double>(),
                    choices[0][3].get<double>());
        }
      }
      if (shape == "quiz" && !wrong_quiz_shown) {
        // A wrong attempt first: the page marks it, says why and offers the instructions.
        json wrong = ValidAnswer(protocol_, step);
        for (auto& [id, answer] : wrong["response"]["answers"].items()) answer = 0;
        ASSERT_EQ(api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                           wrong)
                      .status,
                  200);
        step = api.Get("/api/participants/" + token + "/step").body;
        ShowInBrowser(token, step["id"]);
        EXPECT_EQ(browser_->Execute("return document.querySelectorAll('fieldset.wrong .why')"
                                    ".length;"),
                  1);
        EXPECT_NE(ShownText().find("towards the video you prefer"), std::string::npos)
            << "the protocol's explanation is shown";
        EXPECT_EQ(browser_->Execute("return document.querySelector('details.reread').open && "
                                    "document.querySelector('details.reread').innerText.includes("
                                    "'Sync Videos');"),
                  true)
            << "the instructions to read again";
        Shot(std::string(screen.name) + "_quiz_wrong");
        wrong_quiz_shown = true;
      }
      if (step["kind"] == "complete") break;
      const Reply r =
          api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                   ValidAnswer(protocol_, step));
      ASSERT_EQ(r.status, 200) << r.body;
      step = r.body["next"];
    }
    EXPECT_EQ(seen.size(), 8u) << "every kind of the demo, both query kinds";
    EXPECT_TRUE(wrong_quiz_shown);
  }
  // A landscape phone keeps the videos side by side.
  browser_->EmulateViewport(844, 390, true);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  ShowInBrowser(token, api.Get("/api/participants/" + token + "/step").body["id"]);
  EXPECT_EQ(
      browser_->Execute("const v = [...document.querySelectorAll('.videos video')]"
                        ".map(e => e.getBoundingClientRect());"
                        "return Math.abs(v[0].top - v[1].top) < 1 && v[1].left > v[0].right;"),
      true);
  Shot("phone_landscape_844x390_query");
}

TEST_F(ParticipantPagesTest, TheFetchPreferenceFormFitsEachScreen) {
  protocol_ = ShippedProtocol("fetch_experiment1");
  StartServer();
  const std::string token = ParticipantAt("form");
  Api api(server_->url());
  const std::string step = api.Get("/api/participants/" + token + "/step").body["id"];
  for (const Screen& screen : kScreens) {
    SCOPED_TRACE(screen.name);
    browser_->EmulateViewport(screen.width, screen.height, screen.phone);
    ShowInBrowser(token, step);
    Shot(std::string(screen.name) + "_form");
    for (const std::string& css : kControls.at("form")) EXPECT_EQ(OutsideViewport(css), "") << css;
    EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('legend')].every(l => "
                                "l.getBoundingClientRect().right <= "
                                "l.parentElement.getBoundingClientRect().right + 0.5);"),
              true)
        << "a legend overflows its fieldset";
  }
}

// Issue 26 item 11: at each size, a question's legend sits inside its box (not on its border),
// and a Likert question's points are on one row or one per row, never wrapped 2+2+1: the quiz,
// a preference form with a Likert question, and the rating.
TEST_F(ParticipantPagesTest, LegendsAndLikertPointsKeepTheirPlace) {
  using study::FormFieldType;
  protocol_.preference_form = {{"drive",
                                "How do you like to be driven?",
                                FormFieldType::kChoice,
                                true,
                                {"Calmly", "Quickly", "No preference"}},
                               {"ease",
                                "How easy is it to say how you like to be driven?",
                                FormFieldType::kLikert,
                                true,
                                {"1 Very hard", "2", "3", "4", "5 Very easy"}}};
  StartServer();
  const json likert = json::array({"ease", "rating"});
  Api api(server_->url());
  const std::string token =
      api.Post("/api/studies/demo_driver/participants", json::object()).body["token"];
  json step = api.Get("/api/participants/" + token + "/step").body;
  std::set<std::string> seen;
  for (int guard = 0; guard < 20 && step["kind"] != "survey"; ++guard) {
    const std::string kind = step["kind"];
    if ((kind == "quiz" || kind == "form" || kind == "rating") && seen.insert(kind).second) {
      for (const Screen& screen : kScreens) {
        SCOPED_TRACE(kind + " " + screen.name);
        browser_->EmulateViewport(screen.width, screen.height, screen.phone);
        ShowInBrowser(token, step["id"]);
        Shot(std::string(screen.name) + "_" + kind + "_fields");
        EXPECT_EQ(FieldsetProblems(likert), "");
        for (const std::string& css : kControls.at(kind))
          EXPECT_EQ(OutsideViewport(css), "") << css;
      }
    }
    step = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                    ValidAnswer(protocol_, step))
               .body["next"];
  }
  EXPECT_EQ(seen.size(), 3u);
}

// Item 3: the slider's track is neutral with a tick at its centre, and a screen reader hears what
// the page shows; a video that ended offers Replay, which the keyboard reaches and starts.
TEST_F(ParticipantPagesTest, SliderSaysWhatItShowsAndEndedVideosOfferAReplay) {
  StartServer();
  browser_->EmulateViewport(1280, 720, false);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  json step = api.Get("/api/participants/" + token + "/step").body;
  while (step["query"]["feedback"]["type"] != "scale") {  // a soft-choice block may come first
    step = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                    ValidAnswer(protocol_, step))
               .body["next"];
  }
  ShowInBrowser(token, step["id"]);
  WaitUntilEnabled("#slider");
  EXPECT_EQ(browser_->Execute("return getComputedStyle(document.getElementById('slider'))"
                              ".appearance;"),
            "none")
      << "the browser's own range, with its one-sided fill";
  const json tick = browser_->Execute(
      "const t = document.querySelector('.slider-track'), s = getComputedStyle(t, '::before');"
      "const r = t.getBoundingClientRect();"
      "return [s.content, r.left + r.width / 2, r.left + parseFloat(s.left) + "
      "parseFloat(s.width) / 2];");
  EXPECT_EQ(tick[0], "\"\"") << tick;
  EXPECT_NEAR(tick[1].get<double>(), tick[2].get<double>(), 1) << "the tick is not centred";
  browser_->Type("#slider", "\ue012\ue012\ue012");  // ArrowLeft x3: towards A
  EXPECT_EQ(browser_->Execute("return [document.getElementById('slider-value').textContent,"
                              "document.getElementById('slider').getAttribute('aria-valuetext')];"),
            json::array({"Prefer A (0.3)", "Prefer A (0.3)"}));

  // The 4-second clips end: each shows Replay; Tab from the question's heading reaches it.
  ASSERT_TRUE(browser_->WaitFor(
      "return [...document.querySelectorAll('button.replay')].every(b => !b.hidden && "
      "b.getBoundingClientRect().height > 0);",
      15));
  Shot("desktop_1280x720_query_ended");
  EXPECT_EQ(ReplayProblems(), "");  // small, in a corner (issue 26 item 11)
  browser_->Execute("document.querySelector('h1').focus();");
  browser_->Type("h1", "\ue004");  // Tab
  EXPECT_EQ(browser_->Execute("return document.activeElement.textContent;"), "↻ Replay A");
  browser_->Type("button.replay", "\ue007");  // Enter
  ASSERT_TRUE(browser_->WaitFor(
      "const v = document.querySelector('.videos video'); return !v.paused && !v.ended;"));
  EXPECT_EQ(browser_->Execute("return document.querySelector('button.replay').hidden;"), true);
  browser_->Click("#submit");
  WaitForStepAfter(step["id"]);
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT replays FROM answers").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnInt(0), 1);
}

// Issue 26 item 11: on a phone the stacked videos are as large as the screen allows (as wide as
// the screen, or as tall as the height the question leaves: no empty band below the answer), on
// a part's first question (with its banner) and the next, while the watch hint shows and after
// both videos ended (the hint gone); an ended video's Replay is a small button in a corner.
TEST_F(ParticipantPagesTest, OnAPhoneTheVideosUseTheScreen) {
  protocol_.require_videos_watched = true;
  StartServer();
  browser_->EmulateViewport(390, 844, true);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  json step = api.Get("/api/participants/" + token + "/step").body;
  std::set<std::string> seen;
  for (int guard = 0; guard < 20 && seen.size() < 4; ++guard) {
    if (step["kind"] == "query") {
      const bool first = step["query"]["index"] == 0;
      std::string name = Shape(step) + (first ? "_first" : "_next");
      if (seen.insert(name).second) {
        SCOPED_TRACE(name);
        std::replace(name.begin(), name.end(), '/', '_');
        ShowInBrowser(token, step["id"]);
        Shot("phone_390x844_" + name);
        EXPECT_TRUE(browser_->WaitFor("return !document.querySelector('.hint').hidden;", 1));
        EXPECT_EQ(Settled([&] { return VideoFitProblems(); }, 2), "") << "while the hint shows";
        ASSERT_TRUE(browser_->WaitFor(
            "return [...document.querySelectorAll('.videos video')].every(v => v.ended);", 15));
        EXPECT_TRUE(browser_->WaitFor("return document.querySelector('.hint').hidden;", 5));
        EXPECT_EQ(Settled([&] { return VideoFitProblems(); }), "") << "after the videos ended";
        EXPECT_EQ(Settled([&] { return ReplayProblems(); }), "");
        Shot("phone_390x844_" + name + "_ended");
      }
    }
    step = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                    ValidAnswer(protocol_, step))
               .body["next"];
  }
  EXPECT_EQ(seen.size(), 4u) << "both kinds of question, first and next";
}

// The same in a narrow desktop window, whose scrollbar takes room from the page (a phone's
// floats over it): fitting the videos must not measure the page in a state that scrolls, where
// its texts wrap to more lines than in the fitted page.
TEST_F(ParticipantPagesTest, InANarrowDesktopWindowTheVideosUseTheHeight) {
  StartServer();
  browser_->EmulateViewport(390, 700, false);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  json step = api.Get("/api/participants/" + token + "/step").body;
  for (int guard = 0; guard < 10 && Shape(step) != "query/scale"; ++guard) {
    step = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                    ValidAnswer(protocol_, step))
               .body["next"];
  }
  ASSERT_EQ(Shape(step), "query/scale");
  ShowInBrowser(token, step["id"]);
  EXPECT_EQ(Settled([&] { return VideoFitProblems(); }), "");
  Shot("narrow_window_390x700_query_scale");
}

// Items 4 and 5: the response time runs from the question's first display in this tab, across a
// reload, which meta.reloads counts; the page's events (sync, replay, reload) reach
// client_events, also by sendBeacon when the page is left, and the export has them.
TEST_F(ParticipantPagesTest, ResponseTimesSurviveAReloadAndEventsAreStored) {
  StartServer();
  browser_->EmulateViewport(1366, 768, false);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  const json step = api.Get("/api/participants/" + token + "/step").body;
  const auto first_display = std::chrono::steady_clock::now();  // just before
  ShowInBrowser(token, step["id"]);
  browser_->Click("#sync");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  browser_->Refresh();  // the page hides: its events leave by beacon
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.step === '" +
                                step["id"].get<std::string>() + "';"));
  const bool scale = step["query"]["feedback"]["type"] == "scale";
  WaitUntilEnabled(scale ? "#slider" : "button.choice[data-value='1']");
  if (scale) {
    browser_->Type("#slider", "\ue012");
    browser_->Click("#submit");
  } else {
    browser_->Click("button.choice[data-value='1']");
  }
  WaitForStepAfter(step["id"]);
  const double since_display =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - first_display)
          .count();
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare(
                   "SELECT a.rt_ms, json_extract(a.meta_json, '$.reloads'), "
                   "(julianday(a.received_at) - julianday(s.shown_at)) * 86400000 "
                   "FROM answers a JOIN steps s ON s.id = a.step_id")
                 .value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_GE(row.ColumnInt(0), 1500) << "rt_ms restarted at the reload";
  EXPECT_LE(row.ColumnInt(0), since_display + 100);
  EXPECT_LE(row.ColumnInt(0), row.ColumnDouble(2) + 50) << "longer than the server's own timing";
  EXPECT_EQ(row.ColumnInt(1), 1);

  // The events, with the step they happened on.
  browser_->Navigate("about:blank");  // pagehide: whatever is queued leaves by beacon
  auto kinds = [&] {
    std::set<std::string> found;
    auto q = db->Prepare(
                   "SELECT e.kind FROM client_events e JOIN steps s ON s.id = e.step_id "
                   "WHERE s.public_id = ?")
                 .value();
    EXPECT_TRUE(q.Bind(1, step["id"].get<std::string>()).ok());
    while (q.Step().value()) found.insert(q.ColumnText(0));
    return found;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (kinds().size() < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(kinds().count("sync")) << "sync";
  EXPECT_TRUE(kinds().count("reload")) << "reload";
  const store::Table events =
      store::ExportClientEvents(*db, protocol_.study_id, study::StoredStepKinds()).value();
  EXPECT_GE(events.rows.size(), 2u);
  EXPECT_NE(std::find(events.columns.begin(), events.columns.end(), "client_time"),
            events.columns.end());
  const store::Table answers =
      store::ExportStepTable(*db, study::AnswersTable(), protocol_.study_id).value();
  const auto server_ms = std::find(answers.columns.begin(), answers.columns.end(), "server_ms");
  ASSERT_NE(server_ms, answers.columns.end());
  EXPECT_GE(std::get<std::int64_t>(
                answers.rows[0][static_cast<size_t>(server_ms - answers.columns.begin())]),
            1500);
}

}  // namespace
}  // namespace scalestudy::testing
