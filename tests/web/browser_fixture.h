// The browser tests' fixture: the real server with the shipped demo protocol and a short H.264
// clip linked as every trajectory's video, a headless Chromium through chromedriver, and helpers
// that move a participant through the API and wait for the page.
#ifndef TESTS_WEB_BROWSER_FIXTURE_H_
#define TESTS_WEB_BROWSER_FIXTURE_H_

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "../server/test_server.h"
#include "webdriver.h"

namespace scalestudy::testing {

class BrowserTest : public ::testing::Test {
 protected:
  using json = nlohmann::json;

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
  // The server takes answers at once (no min_answer_ms) unless `options_` says otherwise.
  void StartServer(int port = 0, study::AdminAuth* admin = nullptr) {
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
    options_.port = port;
    options_.admin = admin;
    server_ = std::make_unique<TestServer>(protocol_, db_, dir_, options_);
  }
  // Waits until the page's answer controls take input (min_exposure_ms passed, videos started).
  void WaitUntilEnabled(const std::string& css) {
    ASSERT_TRUE(browser_->WaitFor("const e = document.querySelector(\"" + css +
                                  "\"); return !!e && !e.disabled;"))
        << css << " stayed disabled";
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

  // Whether the shown query answers with the slider (else with the soft-choice buttons).
  bool ShowsSlider() {
    return browser_->Execute("return !!document.getElementById('slider');") == true;
  }
  // Waits until the shown query's answer controls take input.
  void WaitUntilAnswerable() {
    browser_->WaitFor(
        "return [...document.querySelectorAll('#slider, button.choice')].some(e => !e.disabled);");
  }
  // Answers the shown step of `kind` validly with clicks on the page's own controls: the quiz
  // right, the slider one step towards A, the first soft-choice button, the rating `rating`.
  void AnswerByClicks(const std::string& kind, int rating = 3) {
    if (kind == "consent" || kind == "instructions") {
      browser_->Click("button.primary");
    } else if (kind == "quiz") {
      browser_->Click("input[value='" + std::to_string(protocol_.quiz[0].correct) + "']");
      browser_->Click("button[type=submit]");
    } else if (kind == "query" && ShowsSlider()) {
      browser_->Type("#slider", "\ue012");
      browser_->Click("#submit");
    } else if (kind == "query") {
      browser_->Click("button.choice");
    } else if (kind == "rating") {
      browser_->Click("input[name=rating][value='" + std::to_string(rating) + "']");
      browser_->Click("button[type=submit]");
    } else {
      browser_->Click("button[type=submit]");
    }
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
  // On the login page (/admin): the server's admin token, in the form folded under the account
  // login, as a person opens it.
  void LogInWithToken(const std::string& token) {
    browser_->Click("#token-login-toggle");
    browser_->Type("#token", token);
    browser_->Click("#token-login button[type=submit]");
  }
  // On the login page: an account's email and password.
  void LogIn(const std::string& email, const std::string& password) {
    browser_->Type("#email", email);
    browser_->Type("#password", password);
    browser_->Click("#account-login button[type=submit]");
  }
  void Shot(const std::string& name) {
    browser_->Screenshot(std::string(SCALESTUDY_SCREENSHOT_DIR) + "/" + name + ".png");
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  TestServerOptions options_;
  std::unique_ptr<TestServer> server_;
  std::unique_ptr<WebDriver> browser_;
};

// Every block of the demo with a practice question (study/steps/practice_step.cc).
inline study::Protocol DemoWithPracticeQuestions() {
  std::ifstream in(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/demo_driver.json");
  nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json scale = nlohmann::json::array(
      {{{"min", 0.3}, {"max", 1}, {"text", "You said you prefer {A}."}},
       {{"min", -0.2}, {"max", 0.2}, {"text", "You said they are about equal."}},
       {{"min", -1}, {"max", -0.3}, {"text", "You said you prefer {B}."}}});
  for (auto& block : j["blocks"])
    block["practice"] = {
        {"title", "Practice question"}, {"a", "d001"}, {"b", "d002"}, {"feedback", scale}};
  return study::ParseProtocol(j.dump(), "practice.json",
                              std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols")
      .value();
}

// A step's kind, and for a query its kind of feedback: "consent", "query/scale", ...
inline std::string Shape(const nlohmann::json& step) {
  const std::string kind = step["kind"];
  return kind == "query" ? kind + "/" + step["query"]["feedback"]["type"].get<std::string>() : kind;
}

// Every video pauses as soon as it starts playing (so it has started, for the page, but cannot
// end) until the test calls window.playVideos(): checks made "before the videos ended" then do
// not depend on how fast the machine is.
constexpr char kFreezeVideosAtStart[] = R"js(
(() => {
  let frozen = true;
  document.addEventListener('playing', (e) => { if (frozen) e.target.pause(); }, true);
  window.playVideos = () => {
    frozen = false;
    for (const v of document.querySelectorAll('video')) v.play();
  };
})();
)js";

// Stands between the page and the server for the participant's answers (POST .../steps/...), as
// a reverse proxy would: while window.proxy.reply is set ({status, type, body, once}), every
// answer gets that reply instead of reaching the server (`once`: only the next one). Records
// what the page sent (window.proxy.bodies) and how many replies it faked (window.proxy.served).
constexpr char kFakeAnswerReplies[] = R"js(
(() => {
  const real = window.fetch.bind(window);
  window.proxy = { reply: null, bodies: [], served: 0 };
  window.fetch = (resource, init = {}) => {
    const url = typeof resource === 'string' ? resource : resource.url;
    if ((init.method || 'GET') === 'POST' && url.includes('/steps/')) {
      window.proxy.bodies.push(init.body);
      const r = window.proxy.reply;
      if (r) {
        window.proxy.served += 1;
        if (r.once) window.proxy.reply = null;
        return Promise.resolve(new Response(r.body, {
          status: r.status, headers: { 'Content-Type': r.type } }));
      }
    }
    return real(resource, init);
  };
})();
)js";

}  // namespace scalestudy::testing

#endif  // TESTS_WEB_BROWSER_FIXTURE_H_
