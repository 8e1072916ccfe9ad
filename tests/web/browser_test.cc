// The participant pages in real headless Chromium (Debian's chromium and chromedriver), against
// the real server: the demo study played end to end through the pages, the slider's submit gate,
// synced videos, a reload mid-block, and the server going away during a submission. A screenshot
// of every page kind, and of the experimenters' dashboard, is saved under the build folder
// (SCALESTUDY_SCREENSHOT_DIR).
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>

#include "../server/test_server.h"
#include "bot/study_bot.h"
#include "store/database.h"
#include "study/admin_auth.h"
#include "webdriver.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class BrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(WebDriver::Available())
        << "browser tests need Debian's chromium and chromium-driver: run scripts/setup";
    dir_ = TempDir("browser");
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
    std::filesystem::create_directories(SCALESTUDY_SCREENSHOT_DIR);
    browser_ = std::make_unique<WebDriver>();
  }

  // Serves `protocol_` with one 4-second H.264 video and poster linked as every trajectory's.
  void StartServer(int port = 0, const study::AdminAuth* admin = nullptr) {
    const std::string video = dir_ + "/clip.mp4", poster = dir_ + "/clip.jpg";
    if (!std::filesystem::exists(video)) {
      const std::string make =
          "ffmpeg -loglevel error -y -f lavfi -i testsrc=size=320x180:rate=10 -t 4 -c:v libx264 "
          "-pix_fmt yuv420p -movflags +faststart " +
          video + " && ffmpeg -loglevel error -y -i " + video + " -frames:v 1 " + poster;
      ASSERT_EQ(std::system(make.c_str()), 0);
      for (const auto& id : SetFor(protocol_).ids()) {
        std::filesystem::create_symlink(video, dir_ + "/" + id + ".mp4");
        std::filesystem::create_symlink(poster, dir_ + "/" + id + ".jpg");
      }
    }
    server_ = std::make_unique<TestServer>(protocol_, db_, dir_, "0123456789abcdef0123456789abcdef",
                                           port, admin);
  }
  // A participant registered and moved through the API up to the first step of `kind`.
  std::string ParticipantAt(const std::string& kind) {
    httplib::Client api(server_->url());
    const json created = json::parse(
        api.Post("/api/studies/" + protocol_.study_id + "/participants", "{}", "application/json")
            ->body);
    const std::string token = created["token"];
    json step = json::parse(api.Get("/api/participants/" + token + "/step")->body);
    while (step["kind"] != kind) {
      json response = json::object();
      if (step["kind"] == "consent") response = {{"consent", true}};
      if (step["kind"] == "quiz") {
        json answers;
        for (const auto& q : protocol_.quiz) answers[q.id] = q.correct;
        response = {{"attempt", 1}, {"answers", answers}};
      }
      const auto r =
          api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                   json{{"response", response}}.dump(), "application/json");
      EXPECT_EQ(r->status, 200) << r->body;
      step = json::parse(r->body)["next"];
    }
    return token;
  }

  void TearDown() override {
    browser_.reset();
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  std::string AppData(const std::string& key) {
    return browser_->Execute("const a = document.getElementById('app'); return a.dataset." + key +
                             " || '';");
  }
  // Waits until the page shows a step other than `previous`; returns its kind.
  std::string WaitForStepAfter(const std::string& previous, double seconds = 30) {
    EXPECT_TRUE(browser_->WaitFor(
        "const s = document.getElementById('app').dataset.step; return !!s && s !== '" + previous +
            "';",
        seconds))
        << "still at step " << previous;
    return AppData("kind");
  }
  void Shot(const std::string& name) {
    browser_->Screenshot(std::string(SCALESTUDY_SCREENSHOT_DIR) + "/" + name + ".png");
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  std::unique_ptr<TestServer> server_;
  std::unique_ptr<WebDriver> browser_;
};

TEST_F(BrowserTest, PlaysTheDemoThroughThePages) {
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

  // Nothing lost, nothing twice: one row per planned step, 15 answers, two quiz attempts.
  auto db = store::Database::Open(db_).value();
  auto count = [&](const std::string& sql) {
    auto s = db->Prepare(sql).value();
    s.Step().value();
    return s.ColumnInt(0);
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants"), 1);
  EXPECT_EQ(count("SELECT COUNT(*) FROM steps"), 22);
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers"), 15);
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

// Holds every video's play() until the test calls window.releaseVideos(), so that a check made
// "before the videos ended" does not depend on how fast the machine is.
constexpr char kHoldVideos[] = R"js(
(() => {
  const play = HTMLMediaElement.prototype.play;
  const held = new Set();
  let released = false;
  HTMLMediaElement.prototype.play = function () {
    if (released) return play.call(this);
    held.add(this);
    return Promise.resolve();
  };
  window.releaseVideos = () => { released = true; for (const v of held) play.call(v); };
})();
)js";

TEST_F(BrowserTest, WatchGateHoldsTheAnswerUntilBothVideosEnded) {
  protocol_.require_videos_watched = true;
  StartServer();
  browser_->AddScriptOnNewDocument(kHoldVideos);
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('slider');"));
  browser_->Type("#slider", "\ue014");  // ArrowRight: towards B
  const json early = browser_->Execute(
      "return [document.getElementById('submit').disabled, "
      "[...document.querySelectorAll('.videos video')].some(v => v.ended)];");
  ASSERT_EQ(early[1], false) << "a held video ended";
  EXPECT_EQ(early[0], true) << "submit enabled before the videos ended";
  EXPECT_EQ(browser_->Execute("return document.querySelector('.hint').hidden;"), false);
  // The clips play to their end; then the answer can be sent.
  browser_->Execute("window.releaseVideos();");
  EXPECT_TRUE(browser_->WaitFor("return !document.getElementById('submit').disabled;"));
  EXPECT_EQ(browser_->Execute("return [...document.querySelectorAll('.videos video')].every(v => "
                              "v.ended || v.currentTime > 0);"),
            true);
  EXPECT_EQ(browser_->Execute("return document.getElementById('slider-value').textContent;"),
            "Prefer B (0.1)");
  Shot("query_watched");
  const std::string step = AppData("step");
  browser_->Click("#submit");
  EXPECT_EQ(WaitForStepAfter(step), "query");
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
  EXPECT_EQ(CountRows(db_, "participants"), 0);
  EXPECT_EQ(CountRows(db_, "steps"), 0);
  EXPECT_EQ(CountRows(db_, "deletions"), 1);
  browser_->Refresh();  // the link no longer works
  ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('.error');"));
}

TEST_F(BrowserTest, PreferenceFormOfTheFetchStudy) {
  protocol_ = ShippedProtocol("fetch_experiment1");
  StartServer();
  browser_->Navigate(server_->url() + "/p/" + ParticipantAt("form"));
  ASSERT_TRUE(browser_->WaitFor("return document.getElementById('app').dataset.kind === 'form';"));
  Shot("form");
  // Submitting with nothing chosen is stopped by the page (required fields).
  const std::string step = AppData("step");
  browser_->Click("button[type=submit]");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(AppData("step"), step);
  for (const auto& field : protocol_.preference_form) {
    if (field.type == study::FormField::Type::kChoice ||
        field.type == study::FormField::Type::kLikert)
      browser_->Click("input[name='" + field.id + "']");
  }
  browser_->Click("button[type=submit]");
  EXPECT_EQ(WaitForStepAfter(step), "query");
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT response_json FROM surveys WHERE kind = 'form'").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(json::parse(row.ColumnText(0)).size(), protocol_.preference_form.size());
}

TEST_F(BrowserTest, DashboardShowsParticipantsPlotsAndUpdatesLive) {
  const std::string token = "dashboard-test-token-0123456789";
  const study::AdminAuth auth =
      study::AdminAuth::Initialize(*store::Database::Open(db_).value(), token, nullptr).value();
  StartServer(0, &auth);
  bot::BotOptions bots{server_->url(), protocol_.study_id, 3, 2, 5};
  ASSERT_EQ(bot::RunBots(bots, SetFor(protocol_)).completed, 3);
  bots.participants = 1;
  bots.max_steps = 8;  // one still in the first learning block
  bots.seed = 6;
  bot::RunBots(bots, SetFor(protocol_));

  browser_->SetWindowSize(1400, 2600);
  browser_->Navigate(server_->url() + "/admin");
  ASSERT_TRUE(browser_->WaitFor("return !!document.getElementById('token');"));
  browser_->Type("#token", token);
  browser_->Click("button[type=submit]");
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
  EXPECT_EQ(
      browser_->Execute("return document.querySelector('[data-status=completed]').textContent;")
          .get<std::string>(),
      "completed: 3");
  // One participant's posterior: a bar per feature with its spread, and its history.
  browser_->Click("[data-participant='1']");
  const int features = SetFor(protocol_).dimension();
  ASSERT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('[data-chart=posterior]').length === 2;"));
  EXPECT_EQ(count("[data-chart=posterior] rect.bar"), 2 * features);
  EXPECT_EQ(count("[data-chart=posterior] path.error-bar"), 2 * features);
  EXPECT_EQ(count("[data-chart=posterior-history] polyline.series"), 2 * features);
  Shot("dashboard");
  // Live: a new participant appears without reloading the page.
  httplib::Client api(server_->url());
  ASSERT_EQ(api.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
  EXPECT_TRUE(browser_->WaitFor(
      "return document.querySelectorAll('#participant-table [data-participant]').length === 5;",
      15));
}

}  // namespace
}  // namespace scalestudy::testing
