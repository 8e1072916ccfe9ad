// The participant pages in real headless Chromium (Debian's chromium and chromedriver), against
// the real server: the demo study played end to end through the pages, the slider's submit gate,
// synced videos, a reload mid-block, and the server going away during a submission. A screenshot
// of every page kind, and of the experimenters' dashboard, is saved under the build folder
// (SCALESTUDY_SCREENSHOT_DIR).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>

#include "../server/api_client.h"
#include "analysis/bar_chart_svg.h"
#include "bot/study_bot.h"
#include "browser_fixture.h"
#include "http/study_server.h"
#include "store/database.h"
#include "study/accounts.h"
#include "study/admin_auth.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST_F(BrowserTest, PlaysTheDemoThroughThePages) {
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 300;  // a faster walk
  StartServer();
  browser_->Navigate(server_->url() + "/s/demo_driver");
  std::string kind = WaitForStepAfter("");
  std::set<std::string> shot;
  bool reloaded = false, outage = false, narrow = false, quiz_failed = false, went_back = false;
  int scale_queries = 0;
  for (int guard = 0; guard < 60 && kind != "complete"; ++guard) {
    const std::string step = AppData("step");
    if (!shot.count(kind)) {
      if (kind == "query") {  // the first query: let the videos load for the screenshot
        browser_->WaitFor(
            "return [...document.querySelectorAll('.videos video')].every(v => v.readyState >= "
            "2);");
      }
      Shot(kind);
      shot.insert(kind);
    }
    if (kind == "consent" || kind == "instructions") {
      browser_->Click("button.primary");
    } else if (kind == "quiz") {
      // A wrong answer first: the page says so and marks the question.
      const int answer = quiz_failed ? protocol_.quiz[0].correct : 0;
      browser_->Click("input[name=slider_direction][value='" + std::to_string(answer) + "']");
      browser_->Click("button[type=submit]");
      if (!quiz_failed) {
        ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('fieldset.wrong');"));
        EXPECT_NE(browser_->Execute("return document.querySelector('.form-error').textContent;")
                      .get<std::string>()
                      .find("Not quite"),
                  std::string::npos);
        Shot("quiz_retry");
        quiz_failed = true;
        continue;  // the same step again
      }
    } else if (kind == "query" &&
               browser_->Execute("return !!document.getElementById('slider');") == true) {
      // Both videos load and play; Sync restarts both from 0 and they play on.
      ASSERT_TRUE(browser_->WaitFor(
          "return [...document.querySelectorAll('.videos video')].every(v => v.readyState >= 2);"));
      // Events, not a pause: where each video's first seek after the click landed, and whether
      // it was playing then.
      browser_->Execute(
          "window.syncSeen = [...document.querySelectorAll('.videos video')].map(v => {"
          "  const seen = {};"
          "  v.addEventListener('seeked', () => {"
          "    if (!('to' in seen)) Object.assign(seen, {to: v.currentTime, paused: v.paused});"
          "  });"
          "  return seen; });");
      browser_->Click("#sync");
      ASSERT_TRUE(browser_->WaitFor("return window.syncSeen.every(s => 'to' in s);"))
          << browser_->Execute("return window.syncSeen;");
      const json seen = browser_->Execute("return window.syncSeen;");
      ASSERT_EQ(seen.size(), 2u);
      for (const auto& v : seen) {
        EXPECT_LT(v["to"].get<double>(), 0.5) << seen;
        EXPECT_FALSE(v["paused"].get<bool>()) << seen;
      }
      // Submit stays disabled until the participant moves the slider (here with the keyboard).
      WaitUntilEnabled("#slider");
      EXPECT_EQ(browser_->Execute("return document.getElementById('submit').disabled;"), true);
      if (!narrow) {  // a phone-sized window: the videos stack
        browser_->SetWindowSize(390, 844);
        const json tops = browser_->Execute(
            "return [...document.querySelectorAll('.videos figure')].map(f => "
            "f.getBoundingClientRect().top);");
        EXPECT_GT(tops[1].get<double>(), tops[0].get<double>()) << tops;
        Shot("query_phone");
        browser_->SetWindowSize(1280, 900);
        narrow = true;
      }
      browser_->Type("#slider", "\ue012\ue012\ue012");  // ArrowLeft x3: towards A
      EXPECT_EQ(browser_->Execute("return document.getElementById('submit').disabled;"), false);
      EXPECT_EQ(browser_->Execute("return document.getElementById('slider-value').textContent;"),
                "Prefer A (0.3)");
      ++scale_queries;
      if (scale_queries == 3 && !reloaded) {  // a reload mid-block returns to the same query
        browser_->Refresh();
        ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.step === '" +
                                      step + "';"));
        reloaded = true;
        continue;
      }
      browser_->Click("#submit");
    } else if (kind == "query") {  // soft choice
      if (!outage && AppData("step") == step && !shot.count("query_soft")) Shot("query_soft");
      if (!outage) {
        // The server goes away while the participant answers: the page retries the identical
        // request, shows that it is offline, and gets through once the server is back.
        const int port = server_->port();
        WaitUntilEnabled("button.choice[data-value='1']");
        server_.reset();
        browser_->Click("button.choice[data-value='1']");
        EXPECT_TRUE(browser_->WaitFor("return !document.getElementById('offline').hidden;", 10));
        Shot("offline");
        std::this_thread::sleep_for(std::chrono::seconds(2));
        StartServer(port);
        outage = true;
      } else {
        if (!went_back) {  // Back leaves the page; Forward returns to the same step, not another
          browser_->Back();
          browser_->Forward();
          ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.step === '" +
                                        step + "';"));
          went_back = true;
        }
        WaitUntilEnabled("button.choice[data-value='0']");
        browser_->Click("button.choice[data-value='0']");
      }
    } else if (kind == "rating") {
      browser_->Click("input[name=rating][value='4']");
      browser_->Click("button[type=submit]");
    } else if (kind == "survey") {
      browser_->Type("textarea", "Fine, thanks.");
      browser_->Click("button[type=submit]");
    }
    kind = WaitForStepAfter(step);
  }
  ASSERT_EQ(kind, "complete");
  Shot("complete");
  EXPECT_NE(browser_->Execute("return document.querySelector('.code').textContent;"), nullptr);
  EXPECT_EQ(browser_->Execute("return document.querySelector('.code').textContent;"),
            protocol_.completion.code);
  EXPECT_TRUE(reloaded && outage && narrow && quiz_failed && went_back);
  EXPECT_TRUE(browser_->Execute("return document.getElementById('offline').hidden;") == true);
  for (const char* k : {"consent", "instructions", "quiz", "query", "rating", "survey"})
    EXPECT_TRUE(shot.count(k)) << k;

  // Nothing lost, nothing twice: one row per planned step, 15 answers and the validation block's
  // attention check (shown as a query, stored on its own), two quiz attempts.
  auto db = store::Database::Open(db_).value();
  auto count = [&](const std::string& sql) {
    auto s = db->Prepare(sql).value();
    s.Step().value();
    return s.ColumnInt(0);
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants"), 1);
  EXPECT_EQ(count("SELECT COUNT(*) FROM steps"), 23);
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers"), 15);
  EXPECT_EQ(count("SELECT COUNT(*) FROM attention_checks"), 1);
  EXPECT_EQ(count("SELECT COUNT(*) FROM ratings"), 2);
  EXPECT_EQ(count("SELECT COUNT(*) FROM quiz_attempts"), 2);
  EXPECT_EQ(count("SELECT COUNT(*) FROM surveys"), 1);
  // What the page measured: the slider answers are +0.3 (level 13 of 21: towards A), moved, from
  // the start 0,
  // with a response time and the Sync count.
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers a JOIN queries q ON q.step_id = a.step_id WHERE "
                  "q.feedback = 'scale' AND q.role = 'learning' AND a.level = 13 AND a.moved = 1 "
                  "AND a.slider_start = 0 AND a.rt_ms > 0 AND "
                  "json_extract(a.meta_json, '$.syncs') >= 1"),
            5);
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers a JOIN queries q ON q.step_id = a.step_id WHERE "
                  "q.feedback = 'soft_choice' AND a.value = 1"),
            1);
}

// The entry link registers once per browser tab: coming back to it (Back, a reload, a retry
// after a lost reply) returns the same participant; another tab is another participant.
TEST_F(BrowserTest, TheEntryLinkRegistersOncePerTab) {
  StartServer();
  browser_->Navigate(server_->url() + "/s/demo_driver");
  ASSERT_TRUE(browser_->WaitFor("return location.pathname.startsWith('/p/');"));
  const std::string first = browser_->Execute("return location.pathname;");
  browser_->Navigate(server_->url() + "/s/demo_driver");
  ASSERT_TRUE(browser_->WaitFor("return location.pathname.startsWith('/p/');"));
  EXPECT_EQ(browser_->Execute("return location.pathname;"), first);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  browser_->Execute("sessionStorage.clear();");  // as a new tab starts
  browser_->Navigate(server_->url() + "/s/demo_driver");
  ASSERT_TRUE(
      browser_->WaitFor("return location.pathname.startsWith('/p/') && location.pathname "
                        "!== '" +
                        first + "';"));
  EXPECT_EQ(CountRows(db_, "participants"), 2);
}

TEST_F(BrowserTest, UnknownLinksGetAClearPage) {
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + std::string(32, 'A'));
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('.error');"));
  EXPECT_NE(browser_->Execute("return document.querySelector('.error').textContent;")
                .get<std::string>()
                .find("not valid"),
            std::string::npos);
  Shot("unknown_link");
}

// Issue 29 item 3: an answer given while the browser is offline (DevTools' network emulation, as a
// phone losing its signal) is kept on the page behind the banner and stored once the link
// returns, once.
TEST_F(BrowserTest, AnAnswerGivenOfflineIsSentWhenTheLinkReturns) {
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
  const std::string step = AppData("step");
  auto answers = [&] {
    auto db = store::Database::Open(db_).value();
    auto s = db->Prepare("SELECT COUNT(*) FROM answers").value();
    s.Step().value();
    return s.ColumnInt(0);
  };
  auto link = [&](bool offline) {
    browser_->Cdp("Network.enable", json::object());
    browser_->Cdp("Network.emulateNetworkConditions", {{"offline", offline},
                                                       {"latency", 0},
                                                       {"downloadThroughput", -1},
                                                       {"uploadThroughput", -1}});
  };
  const bool slider = browser_->Execute("return !!document.getElementById('slider');") == true;
  WaitUntilEnabled(slider ? "#slider" : "button.choice[data-value='1']");
  link(true);
  if (slider) {
    browser_->Type("#slider", "\ue012\ue012");  // towards A: +0.2
    browser_->Click("#submit");
  } else {
    browser_->Click("button.choice[data-value='1']");
  }
  EXPECT_TRUE(browser_->WaitFor("return !document.getElementById('offline').hidden;", 10));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // still offline: nothing stored
  EXPECT_EQ(answers(), 0);
  EXPECT_EQ(AppData("step"), step) << "the answered question stays on the page";
  link(false);
  EXPECT_NE(WaitForStepAfter(step), "");
  EXPECT_TRUE(browser_->WaitFor("return document.getElementById('offline').hidden;"));
  EXPECT_EQ(answers(), 1);
  auto db = store::Database::Open(db_).value();
  auto value = db->Prepare("SELECT value FROM answers").value();
  ASSERT_TRUE(value.Step().value());
  EXPECT_NEAR(value.ColumnDouble(0), slider ? 0.2 : 1.0, 1e-9);
}

// Issue 29 item 3: a question whose next pair is known ahead (a random block) loads that pair once
// its own can play through; an answered question's videos stop loading (on a slow link they
// would take the next question's bandwidth).
TEST_F(BrowserTest, TheNextKnownPairLoadsAheadAndAnAnsweredPairStopsLoading) {
  for (auto& block : protocol_.blocks)
    if (block.role == study::BlockRole::kLearning) block.algorithm = study::Algorithm::kRandom;
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
  browser_->Execute(
      "window.__removed = [];"
      "new MutationObserver(ms => { for (const m of ms) for (const n of m.removedNodes)"
      "  if (n.querySelectorAll) window.__removed.push(...n.querySelectorAll('video')); })"
      ".observe(document.getElementById('app'), { childList: true, subtree: true });");
  const std::string shown = "[...document.querySelectorAll('.videos video')]";
  ASSERT_TRUE(browser_->WaitFor("return " + shown + ".every(v => v.readyState >= 4);"));
  ASSERT_TRUE(browser_->WaitFor("return warming.length === 2;"))
      << "the next pair is not loading ahead";
  const json ahead = browser_->Execute("return warming.map(v => v.src);");
  const json current = browser_->Execute("return " + shown + ".map(v => v.src);");
  EXPECT_NE(ahead, current);
  const std::string step = AppData("step");
  WaitUntilAnswerable();
  AnswerByClicks("query");
  ASSERT_EQ(WaitForStepAfter(step), "query");
  EXPECT_EQ(browser_->Execute("return " + shown + ".map(v => v.src);"), ahead);
  EXPECT_EQ(browser_->Execute("return window.__removed.length;"), 2);
  EXPECT_EQ(browser_->Execute("return window.__removed.every(v => !v.hasAttribute('src') && "
                              "v.networkState === HTMLMediaElement.NETWORK_EMPTY);"),
            true)
      << "an answered question's videos still load";
}

// Issue 29 item 4: with prefers-reduced-motion nothing plays by itself: the pair waits for its
// play button (and the answer for the pair, as always); each video's accessible name says which
// one it is, how long and that it is silent.
TEST_F(BrowserTest, ReducedMotionWaitsForThePlayButtonAndVideosSayWhatTheyAre) {
  for (const auto& id : SetFor(protocol_).ids())  // the opt-in text alternative
    protocol_.trajectories.descriptions[id] = "Trajectory " + id + " in words.";
  StartServer();
  browser_->Cdp(
      "Emulation.setEmulatedMedia",
      {{"features", json::array({{{"name", "prefers-reduced-motion"}, {"value", "reduce"}}})}});
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
  ASSERT_TRUE(browser_->WaitFor(
      "return [...document.querySelectorAll('.videos video')].every(v => v.readyState >= 1);"));
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('.videos video')].map(v => "
                              "v.getAttribute('aria-label'));"),
            json::array({"Video A, 4 seconds, no sound", "Video B, 4 seconds, no sound"}));
  const json described = browser_->Execute(
      "return [...document.querySelectorAll('.videos video')].map(v => "
      "document.getElementById(v.getAttribute('aria-describedby')).textContent);");
  ASSERT_EQ(described.size(), 2u);
  for (const auto& text : described)
    EXPECT_TRUE(text.get<std::string>().starts_with("Trajectory ")) << described;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // past min_exposure_ms
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('.videos video')].every(v => "
                              "v.paused && v.currentTime === 0);"),
            true);
  EXPECT_EQ(browser_->Execute("return document.querySelector('button.tap').hidden;"), false);
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('#slider, button.choice')]"
                              ".every(e => e.disabled);"),
            true)
      << "no answer before the videos started";
  Shot("reduced_motion");
  browser_->Click("button.tap");
  EXPECT_TRUE(browser_->WaitFor(
      "return [...document.querySelectorAll('#slider, button.choice')].some(e => !e.disabled);"));
  EXPECT_EQ(browser_->Execute("return document.querySelector('button.tap').hidden;"), true);
}

// Issue 26 item 8: a reply that is not the API's JSON (a reverse proxy's HTML error page, an
// empty body), whatever its status, is retried with the identical answer behind the banner; the
// answer stays on the page meanwhile, and once the server is reached again it is stored.
TEST_F(BrowserTest, ANonJsonReplyIsRetriedWithTheSameAnswer) {
  StartServer();
  browser_->AddScriptOnNewDocument(kFakeAnswerReplies);
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  const json fakes = json::array({
      {{"status", 502},
       {"type", "text/html"},
       {"body", "<html><body><h1>502 Bad Gateway</h1><hr>nginx</body></html>"}},
      {{"status", 413},
       {"type", "text/html"},
       {"body", "<html><head><title>413 Request Entity Too Large</title></head></html>"}},
      {{"status", 200}, {"type", "text/html"}, {"body", ""}},
      {{"status", 409}, {"type", "text/plain"}, {"body", ""}},
  });
  std::vector<double> sent;
  for (const json& fake : fakes) {
    SCOPED_TRACE(fake.dump());
    ASSERT_TRUE(
        browser_->WaitFor("return document.getElementById('app').dataset.kind === "
                          "'query';"));
    const std::string step = AppData("step");
    const bool slider = browser_->Execute("return !!document.getElementById('slider');") == true;
    if (slider) {
      WaitUntilEnabled("#slider");
      browser_->Type("#slider", "\ue012\ue012\ue012");  // ArrowLeft x3: towards A
    } else {
      WaitUntilEnabled("button.choice[data-value='1']");
    }
    browser_->Execute("Object.assign(window.proxy, {reply: arguments[0], bodies: [], served: 0});",
                      json::array({fake}));
    browser_->Click(slider ? "#submit" : "button.choice[data-value='1']");
    // The page retries (the fake reply came at least twice) and says so; the answer stays.
    const bool retrying = browser_->WaitFor(
        "return window.proxy.served >= 2 && !document.getElementById('offline').hidden;", 10);
    EXPECT_TRUE(retrying) << "no retry: " << browser_->Execute("return window.proxy.served;")
                          << " fake replies, banner hidden "
                          << browser_->Execute("return document.getElementById('offline').hidden;");
    EXPECT_EQ(AppData("step"), step);
    if (slider) {
      EXPECT_EQ(browser_->Execute("return document.getElementById('slider-value').textContent;"),
                "Prefer A (0.3)");
    }
    browser_->Execute("window.proxy.reply = null;");  // the proxy passes answers again
    if (!retrying) {  // stuck: a reload shows the step again, for the next reply's turn
      browser_->Refresh();
      continue;
    }
    EXPECT_EQ(WaitForStepAfter(step, 15), "query");
    EXPECT_EQ(browser_->Execute("return document.getElementById('offline').hidden;"), true);
    const json bodies = browser_->Execute("return window.proxy.bodies;");
    ASSERT_GE(bodies.size(), 3u);
    for (const auto& body : bodies) EXPECT_EQ(body, bodies[0]) << "a retry changed the answer";
    sent.push_back(json::parse(bodies[0].get<std::string>())["response"]["value"].get<double>());
  }
  // Every answer stored once, as the participant gave it.
  auto db = store::Database::Open(db_).value();
  auto rows = db->Prepare(
                    "SELECT a.value FROM answers a JOIN steps s ON s.id = a.step_id "
                    "ORDER BY s.step_index")
                  .value();
  std::vector<double> stored;
  while (rows.Step().value()) stored.push_back(rows.ColumnDouble(0));
  EXPECT_EQ(stored, sent);
  EXPECT_EQ(sent.size(), fakes.size());
}

TEST_F(BrowserTest, WatchGateHoldsTheAnswerUntilBothVideosEnded) {
  protocol_.require_videos_watched = true;
  StartServer();
  browser_->AddScriptOnNewDocument(kFreezeVideosAtStart);
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('slider');"));
  WaitUntilEnabled("#slider");          // on screen long enough, both videos started
  browser_->Type("#slider", "\ue014");  // ArrowRight: towards B
  const json early = browser_->Execute(
      "return [document.getElementById('submit').disabled, "
      "[...document.querySelectorAll('.videos video')].some(v => v.ended)];");
  ASSERT_EQ(early[1], false) << "a frozen video ended";
  EXPECT_EQ(early[0], true) << "submit enabled before the videos ended";
  EXPECT_EQ(browser_->Execute("return document.querySelector('.hint').hidden;"), false);
  // The clips play to their end; then the answer can be sent.
  browser_->Execute("window.playVideos();");
  WaitUntilEnabled("#submit");
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('.videos video')].every(v => "
                              "v.ended);"),
            true);
  EXPECT_EQ(browser_->Execute("return document.getElementById('slider-value').textContent;"),
            "Prefer B (0.1)");
  Shot("query_watched");
  const std::string step = AppData("step");
  browser_->Click("#submit");
  EXPECT_EQ(WaitForStepAfter(step), "query");
}

// Issue 26 item 9: an answer the server refuses leaves the soft-choice buttons as the page's
// gate says (min_exposure_ms, both videos started and, with require_watched, ended), not simply
// enabled: shut while the videos have not ended, open once they have.
TEST_F(BrowserTest, ARefusedAnswerLeavesTheAnswerGateAsItWas) {
  protocol_.require_videos_watched = true;
  StartServer();
  browser_->AddScriptOnNewDocument(std::string(kFreezeVideosAtStart) + kFakeAnswerReplies);
  const std::string token = ParticipantAt("query");
  Api api(server_->url());
  json step = api.Get("/api/participants/" + token + "/step").body;
  // To the first soft-choice question: a slider block and its rating may come first.
  for (int guard = 0; guard < 10 && Shape(step) != "query/soft_choice"; ++guard) {
    step = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                    ValidAnswer(protocol_, step))
               .body["next"];
  }
  ASSERT_EQ(Shape(step), "query/soft_choice");
  const std::int64_t answers_before = CountRows(db_, "answers");
  browser_->Navigate(server_->url() + "/p/" + token);
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.step === '" +
                                step["id"].get<std::string>() + "';"));
  auto state = [&] {
    return browser_->Execute(
        "return {disabled: [...document.querySelectorAll('button.choice')].map(b => b.disabled),"
        " hint: !document.querySelector('.hint').hidden,"
        " error: document.querySelector('.form-error').textContent};");
  };
  const json all_disabled = json::array({true, true, true});
  // The videos started but cannot end: the gate is shut. No click can send an answer now (the
  // buttons are disabled), so the page's own answer function sends one, as a click that raced
  // the gate would; the server refuses it (0.5 is not a soft choice).
  ASSERT_TRUE(browser_->WaitFor(
      "return [...document.querySelectorAll('.videos video')].every(v => v.readyState >= 2);"));
  EXPECT_EQ(state()["disabled"], all_disabled);
  browser_->Execute("submit({id: document.getElementById('app').dataset.step}, {value: 0.5}, {});");
  ASSERT_TRUE(browser_->WaitFor("return document.querySelector('.form-error').textContent !== '';"))
      << "the refusal was not shown";
  json now = state();
  EXPECT_EQ(now["disabled"], all_disabled) << "a refusal opened the gate: " << now;
  EXPECT_EQ(now["hint"], true) << now;
  // Both videos end: the gate opens; a refused click leaves it open, and the next click answers.
  browser_->Execute("window.playVideos();");
  WaitUntilEnabled("button.choice[data-value='1']");
  browser_->Execute(
      "window.proxy.reply = {status: 422, type: 'application/json', once: true,"
      " body: JSON.stringify({error: {field: 'response', message: 'Refused by the test.'}})};");
  browser_->Click("button.choice[data-value='1']");
  ASSERT_TRUE(browser_->WaitFor(
      "return document.querySelector('.form-error').textContent === 'Refused by the test.';"));
  now = state();
  EXPECT_EQ(now["disabled"], json::array({false, false, false})) << now;
  EXPECT_EQ(now["hint"], false) << now;
  browser_->Click("button.choice[data-value='-1']");
  EXPECT_EQ(WaitForStepAfter(step["id"]), "query");
  EXPECT_EQ(CountRows(db_, "answers"), answers_before + 1);
}

// Issue 26 item 10: a wrong quiz attempt keeps the answers that were right (also across a
// reload) and clears only the wrong ones, which the participant answers again.
TEST_F(BrowserTest, AWrongQuizAttemptKeepsTheRightAnswers) {
  protocol_ = ShippedProtocol("fetch_experiment1");
  ASSERT_EQ(protocol_.quiz.size(), 2u);
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("quiz"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'quiz';"));
  const study::QuizQuestion& right = protocol_.quiz[0];
  const study::QuizQuestion& wrong = protocol_.quiz[1];
  const int wrong_answer = (wrong.correct + 1) % static_cast<int>(wrong.options.size());
  auto radio = [](const std::string& name, int value) {
    return "input[name='" + name + "'][value='" + std::to_string(value) + "']";
  };
  browser_->Click(radio(right.id, right.correct));
  browser_->Click(radio(wrong.id, wrong_answer));
  browser_->Click("button[type=submit]");
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('fieldset.wrong');"));
  auto checked = [&] {
    return browser_->Execute(
        "return [...document.querySelectorAll('input[type=radio]:checked')].map(i => "
        "i.name + '=' + i.value);");
  };
  const json kept = json::array({right.id + "=" + std::to_string(right.correct)});
  EXPECT_EQ(checked(), kept) << "the right answer was cleared, or the wrong one kept";
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('fieldset.wrong input')]"
                              ".map(i => i.name).filter((n, i, all) => all.indexOf(n) === i);"),
            json::array({wrong.id}));
  const std::string step = AppData("step");
  browser_->Refresh();  // the same attempt's answers, after a reload too
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('fieldset.wrong');"));
  EXPECT_EQ(checked(), kept) << "after a reload";
  browser_->Click(radio(wrong.id, wrong.correct));  // only the wrong one answered again
  browser_->Click("button[type=submit]");
  EXPECT_EQ(WaitForStepAfter(step), "form");
  auto db = store::Database::Open(db_).value();
  auto rows = db->Prepare("SELECT response_json FROM quiz_attempts ORDER BY attempt").value();
  ASSERT_TRUE(rows.Step().value());
  ASSERT_TRUE(rows.Step().value());
  EXPECT_EQ(json::parse(rows.ColumnText(0))["answers"],
            (json{{right.id, right.correct}, {wrong.id, wrong.correct}}));
}

// Focus is not an answer: Tab onto and past the slider leaves Submit disabled; a tap on the
// handle at the neutral position is an answer ("No preference", moved false); arrow keys change
// the value (moved true).
TEST_F(BrowserTest, OnlyADeliberateSliderAnswerEnablesSubmit) {
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
  auto slider_query = [&] {
    return browser_->Execute("return !!document.getElementById('slider');") == true;
  };
  auto state = [&] {
    return browser_->Execute(
        "return [document.getElementById('submit').disabled, "
        "document.getElementById('slider-value').textContent, "
        "document.activeElement === document.getElementById('slider')];");
  };
  // To the first slider question (a soft-choice block may come first).
  for (int guard = 0; guard < 10 && !slider_query(); ++guard) {
    const std::string step = AppData("step");
    WaitUntilEnabled("button.choice[data-value='0']");
    browser_->Click("button.choice[data-value='0']");
    WaitForStepAfter(step);
  }
  ASSERT_TRUE(slider_query());
  WaitUntilEnabled("#slider");
  browser_->Type("#slider", "\ue004");  // focuses the slider, then Tab moves on
  json now = state();
  EXPECT_EQ(now[0], true) << "Tab past the slider enabled Submit: " << now;
  EXPECT_EQ(now[1], "Move the slider") << now;
  EXPECT_EQ(now[2], false) << "Tab did not move past the slider";
  browser_->Click("#slider");  // the centre of the track: the handle at 0
  now = state();
  EXPECT_EQ(now[0], false) << "a tap on the handle did not count: " << now;
  EXPECT_EQ(now[1], "No preference") << now;
  std::string step = AppData("step");
  browser_->Click("#submit");
  WaitForStepAfter(step);
  ASSERT_TRUE(slider_query());
  WaitUntilEnabled("#slider");
  browser_->Type("#slider", "\ue012");  // ArrowLeft: towards A
  now = state();
  EXPECT_EQ(now[0], false) << now;
  EXPECT_EQ(now[1], "Prefer A (0.1)") << now;
  step = AppData("step");
  browser_->Click("#submit");
  WaitForStepAfter(step);
  // As stored: the tap at 0 with moved false, the arrow key's 0.1 with moved true.
  auto db = store::Database::Open(db_).value();
  auto rows = db->Prepare(
                    "SELECT a.value, a.moved FROM answers a JOIN steps s ON s.id = a.step_id "
                    "JOIN queries q ON q.step_id = a.step_id WHERE q.feedback = 'scale' "
                    "ORDER BY s.step_index")
                  .value();
  ASSERT_TRUE(rows.Step().value());
  EXPECT_EQ(rows.ColumnDouble(0), 0.0);
  EXPECT_EQ(rows.ColumnInt(1), 0);
  ASSERT_TRUE(rows.Step().value());
  EXPECT_DOUBLE_EQ(rows.ColumnDouble(0), 0.1);
  EXPECT_EQ(rows.ColumnInt(1), 1);
  EXPECT_FALSE(rows.Step().value());
}

// A double click (180 ms between the clicks) on a soft-choice button or on Submit answers one
// question: the next question's controls take no input until it has been on screen for
// min_exposure_ms (1 s) and the server refuses answers sooner than min_answer_ms (300 ms).
TEST_F(BrowserTest, ADoubleClickAnswersOneQuestion) {
  options_.min_answer_ms = std::nullopt;  // the protocol's floors, as served
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
  std::set<std::string> soft_values;
  int sliders = 0, questions = 0;
  for (int guard = 0; guard < 20 && (soft_values.size() < 3 || sliders < 2); ++guard) {
    const std::string step = AppData("step");
    if (AppData("kind") == "rating") {  // between the blocks
      browser_->Click("input[name=rating][value='4']");
      browser_->Click("button[type=submit]");
      WaitForStepAfter(step);
      continue;
    }
    ASSERT_EQ(AppData("kind"), "query");
    if (browser_->Execute("return !!document.getElementById('slider');") == true) {
      WaitUntilEnabled("#slider");
      browser_->Type("#slider", "\ue014");
      WaitUntilEnabled("#submit");
      browser_->DoubleClick("#submit", 180);
      ++sliders;
    } else {
      const std::string value = std::vector<std::string>{"1", "0", "-1"}[questions % 3];
      const std::string button = "button.choice[data-value='" + value + "']";
      WaitUntilEnabled(button);
      browser_->DoubleClick(button, 180);
      soft_values.insert(value);
    }
    ++questions;
    WaitForStepAfter(step);
    // The second click did not answer the question now shown, nor select its words.
    EXPECT_EQ(CountRows(db_, "answers"), questions) << "after question " << questions;
    EXPECT_EQ(browser_->Execute("return String(window.getSelection());"), "")
        << "after question " << questions;
  }
  EXPECT_EQ(soft_values.size(), 3u);
  EXPECT_GE(sliders, 2);
  // Exactly one answer per question, none faster than the floors.
  auto db = store::Database::Open(db_).value();
  auto rows = db->Prepare(
                    "SELECT a.rt_ms, (julianday(a.received_at) - julianday(s.shown_at)) * 86400000 "
                    "FROM answers a JOIN steps s ON s.id = a.step_id")
                  .value();
  int answers = 0;
  while (rows.Step().value()) {
    ++answers;
    EXPECT_GE(rows.ColumnInt(0), 1000) << "rt_ms below min_exposure_ms";
    EXPECT_GE(rows.ColumnDouble(1), 300 - 1) << "answered sooner than min_answer_ms";
  }
  EXPECT_EQ(answers, questions);
}

// A tap on the slider while it is locked (min_exposure_ms) is not an answer: Submit stays
// disabled when the lock ends, and a tap then is one.
TEST_F(BrowserTest, ATapOnTheLockedSliderIsNotAnAnswer) {
  protocol_.randomize_block_order = false;  // the scale block first
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 1500;
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('slider');"));
  ASSERT_EQ(browser_->Execute("return document.getElementById('slider').disabled;"), true);
  browser_->ClickAt("#slider", 0, 0);  // on the handle at 0, before the lock ends
  WaitUntilEnabled("#slider");
  EXPECT_EQ(browser_->Execute("return document.getElementById('submit').disabled;"), true)
      << "a tap during the lock enabled Submit";
  EXPECT_EQ(browser_->Execute("return document.getElementById('slider-value').textContent;"),
            "Move the slider");  // web/i18n/en.json's slider.move, not "No preference"
  browser_->ClickAt("#slider", 0, 0);
  EXPECT_TRUE(browser_->WaitFor("return !document.getElementById('submit').disabled;"));
}

TEST_F(BrowserTest, WithdrawingDeletesTheParticipant) {
  protocol_.allow_withdrawal = true;
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('button.withdraw');"));
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  browser_->Click("button.withdraw");
  browser_->AcceptAlert();  // "Withdraw from the study and delete all your answers?"
  ASSERT_TRUE(
      browser_->WaitFor("return document.getElementById('app').dataset.kind === 'withdrawn';"));
  Shot("withdrawn");
  // The tab no longer names the question (issue 26 item 12).
  EXPECT_EQ(browser_->Execute("return document.title;"), "Withdrawn - " + protocol_.title);
  EXPECT_EQ(CountRows(db_, "participants"), 0);
  EXPECT_EQ(CountRows(db_, "steps"), 0);
  EXPECT_EQ(CountRows(db_, "deletions"), 1);
  browser_->Refresh();  // the link no longer works
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('.error');"));
}

// Issue 26 item 12: "Withdraw" is not offered before consent (there is nothing to withdraw
// from yet); it is once the participant agreed.
TEST_F(BrowserTest, WithdrawIsOfferedOnlyAfterConsent) {
  protocol_.allow_withdrawal = true;
  StartServer();
  browser_->Navigate(server_->url() + "/s/demo_driver");
  ASSERT_EQ(WaitForStepAfter(""), "consent");
  EXPECT_EQ(browser_->Execute("return !!document.querySelector('button.withdraw');"), false)
      << "withdrawal offered before consent";
  const std::string consent = AppData("step");
  browser_->Click("button.primary");  // I agree
  EXPECT_EQ(WaitForStepAfter(consent), "instructions");
  EXPECT_EQ(browser_->Execute("return !!document.querySelector('button.withdraw');"), true);
}

// Issue 26 item 12: required fields say so where they are asked (visibly, a * after the question
// that the form explains, and to assistive technology: `required`, and aria-required on a radio
// group); optional ones do not, and the form goes through with them left empty.
TEST_F(BrowserTest, RequiredFieldsAreMarkedAsRequired) {
  protocol_ = ShippedProtocol("fetch_experiment1");  // its form: five required choices
  using study::FormFieldType;
  protocol_.preference_form.push_back({"ease",
                                       "How easy is it to say what you prefer?",
                                       FormFieldType::kLikert,
                                       true,
                                       {"1 Very hard", "2", "3", "4", "5 Very easy"}});
  protocol_.preference_form.push_back({"experience",
                                       "Years of experience with robots",
                                       FormFieldType::kNumber,
                                       true,
                                       {},
                                       0,
                                       0,
                                       50});
  protocol_.preference_form.push_back(
      {"pets", "Pets at home", FormFieldType::kChoice, false, {"None", "Some"}});
  protocol_.preference_form.push_back(
      {"notes", "Anything else?", FormFieldType::kText, false, {}, 2000});
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("form"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'form';"));
  json fields = json::array();
  for (const auto& f : protocol_.preference_form) fields.push_back({f.id, f.required});
  const json marks = browser_->Execute(R"js(
    return arguments[0].map(([id, required]) => {
      const controls = [...document.getElementsByName(id)];
      const radio = controls[0].type === 'radio';
      const group = controls[0].closest('fieldset');
      const label = radio ? group.querySelector('legend')
                          : document.querySelector(`label[for="${controls[0].id}"]`);
      return [id, required, /\*\s*$/.test(label.innerText),
              controls.every((c) => c.required),
              radio ? group.getAttribute('aria-required') === 'true' : controls[0].required];
    });
  )js",
                                       json::array({fields}));
  EXPECT_NE(browser_->Execute("return document.querySelector('form').innerText;")
                .get<std::string>()
                .find("Questions marked * need an answer."),
            std::string::npos);
  for (const auto& m : marks) {
    const bool required = m[1];
    EXPECT_EQ(m[2], required) << m[0] << ": shown as required";
    EXPECT_EQ(m[3], required) << m[0] << ": `required`";
    EXPECT_EQ(m[4], required) << m[0] << ": aria-required";
  }
  Shot("form_required");
  // Only the required fields answered: the form goes through.
  const std::string step = AppData("step");
  for (const auto& f : protocol_.preference_form) {
    if (!f.required) continue;
    if (f.type == FormFieldType::kNumber) browser_->Type("input[name='" + f.id + "']", "3");
    if (f.type == FormFieldType::kChoice || f.type == FormFieldType::kLikert)
      browser_->Click("input[name='" + f.id + "']");
  }
  browser_->Click("button[type=submit]");
  EXPECT_EQ(WaitForStepAfter(step), "query");
}

TEST_F(BrowserTest, PreferenceFormOfTheFetchStudy) {
  protocol_ = ShippedProtocol("fetch_experiment1");
  StartServer();
  browser_->AddScriptOnNewDocument(kFakeAnswerReplies);  // only to see what the page sends
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("form"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'form';"));
  Shot("form");
  // Submitting with nothing chosen is stopped by the page (required fields): the browser's own
  // check refuses the form, an `invalid` event for each unanswered field, and the page sends
  // nothing (the server would refuse it too, so the step staying is no proof). The check and a
  // submission both run within the click, before it returns.
  const std::string step = AppData("step");
  browser_->Execute(
      "window.invalidFields = new Set(); document.querySelector('form').addEventListener("
      "'invalid', (e) => window.invalidFields.add(e.target.name), true);");
  browser_->Click("button[type=submit]");
  ASSERT_TRUE(browser_->WaitFor("return window.invalidFields.size > 0;", 5))
      << "the page did not refuse the empty form; it sent "
      << browser_->Execute("return window.proxy.bodies;");
  std::vector<std::string> required;
  for (const auto& field : protocol_.preference_form) required.push_back(field.id);
  std::sort(required.begin(), required.end());
  EXPECT_EQ(browser_->Execute("return [...window.invalidFields].sort();"), json(required));
  EXPECT_EQ(browser_->Execute("return window.proxy.bodies;"), json::array());
  EXPECT_EQ(AppData("step"), step);
  for (const auto& field : protocol_.preference_form) {
    if (field.type == study::FormFieldType::kChoice || field.type == study::FormFieldType::kLikert)
      browser_->Click("input[name='" + field.id + "']");
  }
  browser_->Click("button[type=submit]");
  EXPECT_EQ(WaitForStepAfter(step), "query");
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT response_json FROM surveys WHERE kind = 'form'").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(json::parse(row.ColumnText(0)).size(), protocol_.preference_form.size());
}

// A lab's server with two studies: the dashboard offers a switcher, the choice is the page's
// address, and the header fits a phone.
TEST_F(BrowserTest, TheDashboardSwitchesBetweenTheStudiesOfOneServer) {
  const std::string token = "switcher-test-token-0123456789";
  const auto auth = study::AdminAuth::Open(db_, token, nullptr).value();
  study::Protocol second = WithLightSampler(protocol_);
  second.study_id = "lab_second";
  second.title = "A second study";
  const std::string secret = "0123456789abcdef0123456789abcdef";
  http::StudyCatalog catalog;
  for (const study::Protocol& p : {WithLightSampler(protocol_), second})
    catalog.Put(std::make_shared<http::ServedStudy>(
        std::shared_ptr<study::StudyEngine>(
            study::StudyEngine::Create(p, SetFor(protocol_), {db_, secret}).value()),
        dir_));
  http::ServerOptions options;
  options.web_dir = std::string(SCALESTUDY_SOURCE_DIR) + "/web";
  options.admin = auth.get();
  http::StudyServer server(catalog, options);
  const int port = server.Bind("127.0.0.1", 0).value();
  std::thread serving([&] { server.Run(); });
  const std::string url = "http://127.0.0.1:" + std::to_string(port);
  httplib::Client api(url);
  ASSERT_EQ(api.Post("/api/studies/lab_second/participants", "{}", "application/json")->status,
            201);

  // An account: viewer of the demo, owner of the second study, its password set as the setup
  // link sets it.
  {
    auto db = store::Database::Open(db_).value();
    const auto link = study::AddAccount(*db, "member@lab.example", "experimenter", "test").value();
    ASSERT_TRUE(auth->CompleteSetup(link.token, "member's password").ok());
    ASSERT_TRUE(
        study::GrantStudyRole(*db, "member@lab.example", protocol_.study_id, "viewer", "test")
            .ok());
    ASSERT_TRUE(
        study::GrantStudyRole(*db, "member@lab.example", "lab_second", "owner", "test").ok());
  }

  // On a desktop with the admin token, on a phone with the account (after logging out).
  for (const auto& [width, height, name] :
       {std::tuple{1280, 900, "desktop"}, std::tuple{390, 844, "phone"}}) {
    browser_->SetWindowSize(width, height);
    browser_->Navigate(url + "/admin");  // the first study, whatever was chosen before
    const bool phone = std::string(name) == "phone";
    if (phone) {
      ASSERT_TRUE(
          browser_->WaitFor("return !!document.querySelector('form[action=\"/admin/logout\"]');"));
      browser_->Click("form[action='/admin/logout'] button");
    }
    ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('email');")) << name;
    if (phone) {
      Shot("admin_login_phone");
      LogIn("member@lab.example", "member's password");
    } else {
      LogInWithToken(token);
    }
    ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('study-switcher');")) << name;
    EXPECT_EQ(browser_->Execute("return document.querySelector('h1').textContent;"),
              protocol_.title);
    EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('#study-switcher option')]"
                                ".map((o) => o.value);"),
              json::array({"demo_driver", "lab_second"}));
    browser_->Execute(
        "const s = document.getElementById('study-switcher');"
        "s.value = 'lab_second'; s.dispatchEvent(new Event('change'));");
    ASSERT_TRUE(
        browser_->WaitFor("return location.search === '?study=lab_second' && "
                          "document.querySelector('h1')?.textContent === 'A second study' "
                          "&& !!document.getElementById('counts');"))
        << name;
    EXPECT_NE(browser_->Execute("return document.getElementById('counts').textContent;")
                  .get<std::string>()
                  .find("1 participants"),
              std::string::npos);
    EXPECT_EQ(browser_->Execute("return document.getElementById('study-switcher').value;"),
              "lab_second");
    // The second study is the account's own (owner) and the token's: its audit log is shown.
    EXPECT_TRUE(browser_->WaitFor("return !!document.getElementById('audit-table');")) << name;
    // Nothing wider than the screen; the switcher is labelled and big enough to tap.
    EXPECT_EQ(browser_->Execute("return document.documentElement.scrollWidth <= innerWidth;"), true)
        << name;
    EXPECT_GE(browser_
                  ->Execute("return document.getElementById('study-switcher')"
                            ".getBoundingClientRect().height;")
                  .get<double>(),
              24.0);
    EXPECT_EQ(browser_->Execute("return document.getElementById('study-switcher').labels.length;"),
              1);
    Shot(std::string("dashboard_switcher_") + name);
  }
  server.Stop();
  serving.join();
}

TEST_F(BrowserTest, DashboardShowsParticipantsPlotsAndUpdatesLive) {
  const std::string token = "dashboard-test-token-0123456789";
  const auto auth = study::AdminAuth::Open(db_, token, nullptr).value();
  StartServer(0, auth.get());
  bot::BotOptions bots{server_->url(), protocol_.study_id, 3, 2, 5};
  ASSERT_EQ(bot::RunBots(bots, SetFor(protocol_)).completed, 3);
  bots.participants = 1;
  bots.max_steps = 8;  // one still in the first learning block
  bots.seed = 6;
  bot::RunBots(bots, SetFor(protocol_));

  browser_->SetWindowSize(1400, 2600);
  browser_->Navigate(server_->url() + "/admin");
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('token');"));
  LogInWithToken(token);
  auto count = [&](const std::string& css) {
    return browser_->Execute("return document.querySelectorAll(\"" + css + "\").length;")
        .get<int>();
  };
  // Study-wide: a bar with its error bar per learning condition (two in the demo).
  ASSERT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('[data-chart=log-likelihood] rect.bar').length === 2;"));
  EXPECT_EQ(count("[data-chart=log-likelihood] path.error-bar"), 2);
  EXPECT_EQ(count("[data-chart=rating] rect.bar"), 2);
  EXPECT_EQ(count("#participant-table [data-participant]"), 4);
  // The downloads are the export's files, the step kinds' own tables included.
  for (const char* file : {"answers", "participants_wide", "practice_answers", "study"})
    EXPECT_EQ(count(std::string("a[href$='/export/") + file + ".csv']"), 1) << file;
  EXPECT_EQ(
      browser_->Execute("return document.querySelector('[data-status=completed]').textContent;")
          .get<std::string>(),
      "completed: 3");
  // No empty section before a participant is chosen; each completed participant's time to
  // complete and time per block.
  EXPECT_EQ(browser_->Execute("return document.getElementById('participant-detail').hidden;"),
            true);
  // Per row: the texts of both cells and whether they read as durations ("41 s", "2 min 5 s";
  // per block "41 s · 38 s · 40 s", the demo's three blocks). std::regex is avoided here: GCC 12
  // warns inside it under the sanitizers' -Werror build.
  const json times = browser_->Execute(
      "const head = [...document.querySelectorAll('#participant-table th')].map(t => "
      "t.textContent);"
      "const at = head.indexOf('Time to complete'), d = '[0-9]+ (s|min [0-9]+ s)';"
      "return [...document.querySelectorAll('#participant-table [data-participant]')].map(r => {"
      "  const total = r.children[at].textContent, blocks = r.children[at + 1].textContent;"
      "  return [total, blocks, new RegExp('^' + d + '$').test(total),"
      "          new RegExp('^' + d + ' · ' + d + ' · ' + d + '$').test(blocks)]; });");
  ASSERT_EQ(times.size(), 4u) << times;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(times[i][2], true) << times;
    EXPECT_EQ(times[i][3], true) << times;
  }
  EXPECT_EQ(times[3][0], "—") << "not completed";
  // One participant's posterior: a bar per feature with its spread, and its history.
  browser_->Click("[data-participant='1']");
  const int features = SetFor(protocol_).dimension();
  ASSERT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('[data-chart=posterior]').length === 2;"));
  EXPECT_EQ(browser_->Execute("return document.getElementById('participant-detail').hidden;"),
            false);
  EXPECT_NE(browser_->Execute("return document.getElementById('participant-detail').textContent;")
                .get<std::string>()
                .find("time to complete"),
            std::string::npos);
  EXPECT_EQ(count("[data-chart=posterior] rect.bar"), 2 * features);
  EXPECT_EQ(count("[data-chart=posterior] path.error-bar"), 2 * features);
  EXPECT_EQ(count("[data-chart=posterior-history] polyline.series"), 2 * features);
  Shot("dashboard");
  // Deleting asks first; dismissed, nothing is deleted; confirmed, the participant is gone.
  browser_->Click("#participant-detail button.danger");
  browser_->DismissAlert();
  EXPECT_EQ(CountRows(db_, "deletions"), 0);
  browser_->Click("#participant-detail button.danger");
  browser_->AcceptAlert();
  ASSERT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('#participant-table [data-participant]').length === 3;"));
  EXPECT_EQ(CountRows(db_, "deletions"), 1);
  EXPECT_EQ(count("[data-participant='1']"), 0);
  // Live: a new participant appears without reloading the page.
  httplib::Client api(server_->url());
  ASSERT_EQ(api.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
  EXPECT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('#participant-table [data-participant]').length === 4;",
      15));
  // Closing asks first; dismissed, nothing changes; confirmed, the page's request (with the
  // session cookie and the page's own Origin) closes the study.
  browser_->Click("#open-close");
  browser_->DismissAlert();
  EXPECT_EQ(json::parse(api.Get("/api/studies/demo_driver")->body)["open"], true);
  browser_->Click("#open-close");
  browser_->AcceptAlert();
  ASSERT_TRUE(browser_->WaitFor(
      "return document.getElementById('open-close').textContent === 'Open the study';"));
  EXPECT_EQ(json::parse(api.Get("/api/studies/demo_driver")->body)["open"], false);
  // Logging out ends the session: the dashboard's data needs a new login.
  browser_->Click("header form button[type=submit]");
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('token');"));
  EXPECT_EQ(
      browser_->Execute("return fetch('/api/admin/studies/demo_driver').then(r => r.status);"),
      401);
}

// The analysis and simulation reports' bar charts, drawn by Chromium: every piece of text, the
// turned labels under the bars included, lies inside the drawing however long the labels are.
TEST_F(BrowserTest, ReportChartsKeepEveryLabelInside) {
  analysis::BarChart chart{"Validation log-likelihood", "log-likelihood", {}, {}, {}};
  for (const char* label : {"Soft Choice - Information Gain", "Scale - Information Gain",
                            "A condition whose name is much longer than any sensible one",
                            "Scale - Random", "Soft Choice - Random", "B"})
    chart.bars.push_back({label, -30.0, 2.0, 0});
  chart.bars.push_back({"Validation (mixed feedback) - Information Gain", -12.0, 1.0, 1});
  const std::string page = dir_ + "/chart.html";
  std::ofstream(page) << "<!doctype html><body style=\"margin:0\">" << analysis::BarChartSvg(chart)
                      << "</body>";
  browser_->SetWindowSize(1400, 900);
  browser_->Navigate("file://" + page);
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('svg text');"));
  const json outside = browser_->Execute(R"js(
    const box = document.querySelector('svg').getBoundingClientRect();
    return [...document.querySelectorAll('svg text')].filter((t) => {
      const r = t.getBoundingClientRect();
      return r.left < box.left || r.right > box.right || r.top < box.top || r.bottom > box.bottom;
    }).map((t) => t.textContent);
  )js");
  EXPECT_TRUE(outside.empty()) << outside.dump();
  EXPECT_GE(browser_->Execute("return document.querySelectorAll('svg text').length;").get<int>(),
            1 + 7 + 1 + 3)  // the title, the labels, the value axis' title and its ticks
      << "the chart lost some of its text";
  Shot("report_chart");
}

}  // namespace
}  // namespace scalestudy::testing

namespace scalestudy::testing {
namespace {

// A practice question looks like a question without the block's counter; its answer is followed
// by the protocol's words for it (sides named as the participant sees them), then Continue goes
// to the block's first question. At desktop and phone sizes (screenshots practice_*).
TEST_F(BrowserTest, APracticeQuestionAnswersBackInTheProtocolsWords) {
  protocol_ = DemoWithPracticeQuestions();
  StartServer();
  for (const auto& [name, width, height] : std::vector<std::tuple<std::string, int, int>>{
           {"desktop", 1280, 800}, {"phone", 390, 844}}) {
    browser_->SetWindowSize(width, height);
    browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
    ASSERT_TRUE(
        browser_->WaitFor("return document.getElementById('app').dataset.kind === 'query';"));
    EXPECT_EQ(browser_->Execute("return document.querySelector('.practice-banner').textContent;"),
              "Practice question");
    EXPECT_EQ(browser_->Execute("return document.querySelector('.progress').textContent"
                                ".includes('question');"),
              false);
    EXPECT_EQ(browser_->Execute("return document.title.startsWith('Practice question');"), true);
    const bool slider = ShowsSlider();
    WaitUntilAnswerable();
    Shot("practice_question_" + name);
    if (slider) {
      browser_->Type("#slider", "\ue012\ue012\ue012\ue012");  // four steps towards A: 0.4
      WaitUntilEnabled("#submit");
      browser_->Click("#submit");
    } else {
      WaitUntilEnabled("button.choice[data-value='1']");
      browser_->Click("button.choice[data-value='1']");
    }
    ASSERT_TRUE(browser_->WaitFor(
        "return document.getElementById('app').dataset.kind === 'practice_feedback';"));
    const std::string side = width < 700 ? "A (top)" : "A (left)";
    EXPECT_EQ(browser_->Execute("return document.querySelector('.practice-feedback').textContent;"),
              "You said you prefer " + side + ".");
    Shot("practice_feedback_" + name);
    browser_->Click("#continue");
    ASSERT_TRUE(browser_->WaitFor(
        "const a = document.getElementById('app'); return a.dataset.kind === 'query' && "
        "!document.querySelector('.practice-banner');"));
    EXPECT_EQ(browser_->Execute("return document.querySelector('.progress').textContent"
                                ".includes('question 1 of');"),
              true);
  }
  EXPECT_EQ(CountRows(db_, "practice_answers"), 2);
  EXPECT_EQ(CountRows(db_, "answers"), 0);
}

}  // namespace
}  // namespace scalestudy::testing
