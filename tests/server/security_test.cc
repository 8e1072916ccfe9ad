// What a stranger on the internet can and cannot do: every response carries the security headers
// (a script-only-from-here CSP, no referrer, no framing, no sniffing), the pages have no inline
// script or style for the CSP to block, deep JSON, too many headers and invalid UTF-8 are refused
// before anything is stored, guessing participant links from one address is slowed down, and no
// token or Prolific id reaches the log.
#include <gtest/gtest.h>

#include <cctype>
#include <condition_variable>
#include <fstream>
#include <sstream>

#include "http/request_limits.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(RequestLimitsTest, JsonNestingCountsBracketsOutsideStrings) {
  EXPECT_TRUE(http::JsonNestingWithin(R"({"a": [1, {"b": [2]}]})", 4));
  EXPECT_FALSE(http::JsonNestingWithin(R"({"a": [1, {"b": [2]}]})", 3));
  EXPECT_TRUE(http::JsonNestingWithin(R"({"a": "[[[[[[{{{{"})", 1));
  EXPECT_TRUE(http::JsonNestingWithin(R"({"a": "\"[[[[", "b": 1})", 1));  // escaped quote
  EXPECT_FALSE(http::JsonNestingWithin(std::string(33, '[') + std::string(33, ']'), 32));
  EXPECT_TRUE(http::JsonNestingWithin(std::string(32, '[') + std::string(32, ']'), 32));
  EXPECT_TRUE(http::JsonNestingWithin("", 0));
}

TEST(RequestLimitsTest, UnknownTokensFromOneAddressAreLimitedForTheirWindow) {
  http::AddressRateLimiter limiter(3, std::chrono::seconds(60));
  const auto t0 = http::AddressRateLimiter::Clock::now();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.1", t0), 0);
    limiter.Record("10.0.0.1", t0);
  }
  EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.1", t0), 61);
  EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.1", t0 + std::chrono::seconds(30)), 31);
  EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.2", t0), 0);  // another address
  EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.1", t0 + std::chrono::seconds(60)), 0);
  limiter.Record("10.0.0.1", t0 + std::chrono::seconds(61));  // a new window
  EXPECT_EQ(limiter.RetryAfterSeconds("10.0.0.1", t0 + std::chrono::seconds(61)), 0);
}

// The start tags of an HTML text ("<name attr=...>"), without the angle brackets.
std::vector<std::string> StartTags(const std::string& html) {
  std::vector<std::string> tags;
  for (size_t at = html.find('<'); at != std::string::npos; at = html.find('<', at + 1)) {
    const size_t end = html.find('>', at);
    if (end == std::string::npos) break;
    if (at + 1 < html.size() && std::isalpha(static_cast<unsigned char>(html[at + 1])))
      tags.push_back(html.substr(at + 1, end - at - 1));
  }
  return tags;
}

TEST(WebPagesTest, NoInlineScriptStyleOrHandlers) {
  const std::string web = std::string(SCALESTUDY_SOURCE_DIR) + "/web";
  int pages = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(web)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".html" && ext != ".js") continue;
    std::stringstream text;
    text << std::ifstream(entry.path()).rdbuf();
    const std::string s = text.str();
    if (ext == ".js") {
      EXPECT_EQ(s.find("innerHTML"), std::string::npos) << entry.path();
      EXPECT_EQ(s.find("eval("), std::string::npos) << entry.path();
      continue;
    }
    ++pages;
    for (const std::string& tag : StartTags(s)) {
      std::istringstream words(tag);
      std::string name, attribute;
      words >> name;
      EXPECT_NE(name, "style") << entry.path() << ": inline style";
      bool has_src = false;
      while (words >> attribute) {
        has_src |= attribute.rfind("src=", 0) == 0;
        EXPECT_NE(attribute.rfind("style=", 0), 0u) << entry.path() << ": <" << tag << ">";
        const bool handler = attribute.size() > 2 && attribute.rfind("on", 0) == 0 &&
                             attribute.find('=') != std::string::npos;
        EXPECT_FALSE(handler) << entry.path() << ": <" << tag << ">";
      }
      if (name == "script") {
        EXPECT_TRUE(has_src) << entry.path() << ": inline script";
      }
    }
  }
  EXPECT_GE(pages, 4);  // start, participant, admin login, admin
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("security");
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
    std::ofstream(dir_ + "/" + SetFor(protocol_).ids()[0] + ".jpg") << "poster";
    server_ = std::make_unique<TestServer>(protocol_, db_, dir_, "0123456789abcdef0123456789abcdef",
                                           0, nullptr, [this](const std::string& line) {
                                             std::lock_guard lock(log_mutex_);
                                             log_ += line + "\n";
                                             logged_.notify_all();
                                           });
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  // A registered participant's token, through the start link's query string as Prolific sends it.
  std::string Register(const std::string& pid) {
    httplib::Client api(server_->url());
    EXPECT_EQ(api.Get("/s/demo_driver?PROLIFIC_PID=" + pid + "&STUDY_ID=s1&SESSION_ID=x1")->status,
              200);
    auto r = api.Post("/api/studies/demo_driver/participants",
                      json{{"prolific_pid", pid}, {"study_id", "s1"}, {"session_id", "x1"}}.dump(),
                      "application/json");
    EXPECT_EQ(r->status, 201) << r->body;
    return json::parse(r->body)["token"];
  }
  std::int64_t TotalRows() {
    std::int64_t n = 0;
    for (const char* t : {"participants", "steps", "answers", "surveys", "quiz_attempts"})
      n += CountRows(db_, t);
    return n;
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  std::unique_ptr<TestServer> server_;
  // The log once it holds every one of `lines` (the server writes a request's line after its
  // reply, on its own thread), or as it is after a minute.
  std::string LogWith(std::initializer_list<std::string> lines) {
    std::unique_lock lock(log_mutex_);
    logged_.wait_for(lock, std::chrono::minutes(1), [&] {
      for (const auto& line : lines)
        if (log_.find(line) == std::string::npos) return false;
      return true;
    });
    return log_;
  }

  std::mutex log_mutex_;
  std::condition_variable logged_;
  std::string log_;
};

TEST_F(SecurityTest, EveryResponseCarriesTheSecurityHeaders) {
  httplib::Client client(server_->url());
  const std::string token = Register("PID5555");
  const std::string poster = "/media/demo_driver/" + SetFor(protocol_).ids()[0] + ".jpg";
  for (const std::string& path :
       {std::string("/healthz"), std::string("/s/demo_driver"), "/p/" + token,
        std::string("/assets/participant.js"), "/api/participants/" + token + "/step",
        std::string("/api/studies/demo_driver"), std::string("/admin"), poster,
        std::string("/favicon.ico"), std::string("/nothing"), std::string("/api/nothing")}) {
    auto r = client.Get(path);
    ASSERT_TRUE(r) << path;
    const std::string csp = r->get_header_value("Content-Security-Policy");
    EXPECT_NE(csp.find("script-src 'self'"), std::string::npos) << path;
    EXPECT_NE(csp.find("frame-ancestors 'none'"), std::string::npos) << path;
    EXPECT_EQ(csp.find("unsafe"), std::string::npos) << path;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff") << path;
    // The dashboard's page sends its own origin with its requests (their Origin is checked); its
    // address holds no secret. Every other response: no referrer, as participant links do.
    EXPECT_EQ(r->get_header_value_count("Referrer-Policy"), 1u) << path;
    EXPECT_EQ(r->get_header_value("Referrer-Policy"),
              path == "/admin" ? "same-origin" : "no-referrer")
        << path;
    EXPECT_EQ(r->get_header_value("X-Frame-Options"), "DENY") << path;
  }
}

TEST_F(SecurityTest, EveryPageLinksAnIconThatIsServedAndSoIsFaviconIco) {
  httplib::Client client(server_->url());
  const std::string token = Register("PID6666");
  for (const std::string& path :
       {std::string("/s/demo_driver"), "/p/" + token, std::string("/admin")}) {
    auto page = client.Get(path);
    ASSERT_TRUE(page && page->status == 200) << path;
    const std::string link = R"(<link rel="icon" href=")";
    const size_t at = page->body.find(link);
    ASSERT_NE(at, std::string::npos) << path;
    const size_t start = at + link.size();
    const std::string icon = page->body.substr(start, page->body.find('"', start) - start);
    auto r = client.Get(icon);
    ASSERT_TRUE(r) << icon;
    EXPECT_EQ(r->status, 200) << path << " links " << icon;
    EXPECT_EQ(r->get_header_value("Content-Type"), "image/svg+xml") << icon;
  }
  // What a browser asks for on its own, whatever the page links.
  auto ico = client.Get("/favicon.ico");
  ASSERT_TRUE(ico);
  EXPECT_EQ(ico->status, 200);
  EXPECT_EQ(ico->get_header_value("Content-Type"), "image/svg+xml");
  EXPECT_NE(ico->body.find("<svg"), std::string::npos);
}

TEST_F(SecurityTest, DeepJsonManyHeadersAndInvalidUtf8AreRefusedBeforeAnythingIsStored) {
  httplib::Client client(server_->url());
  const std::string token = Register("PID1");
  const json step = json::parse(client.Get("/api/participants/" + token + "/step")->body);
  const std::string submit =
      "/api/participants/" + token + "/steps/" + step["id"].get<std::string>();
  const std::int64_t rows = TotalRows();

  auto deep = client.Post(submit, std::string(40, '[') + std::string(40, ']'), "application/json");
  EXPECT_EQ(deep->status, 400);
  EXPECT_NE(json::parse(deep->body)["error"]["message"].get<std::string>().find("nested"),
            std::string::npos);
  auto deep_create = client.Post(
      "/api/studies/demo_driver/participants",
      R"({"label": )" + std::string(40, '[') + std::string(40, ']') + "}", "application/json");
  EXPECT_EQ(deep_create->status, 400);

  httplib::Headers many;
  for (int i = 0; i < 100; ++i) many.emplace("X-Filler-" + std::to_string(i), "x");
  auto crowded = client.Get("/api/participants/" + token + "/step", many);
  EXPECT_EQ(crowded->status, 431);
  EXPECT_EQ(json::parse(crowded->body)["error"]["field"], "headers");

  for (const std::string& bad : {std::string("\xff\xfe"), std::string("\xc3\x28"),
                                 std::string("\xed\xa0\x80")}) {  // lone surrogate
    auto r =
        client.Post(submit, R"({"response": {"consent": true}, "meta": {"x": ")" + bad + "\"}}",
                    "application/json");
    EXPECT_EQ(r->status, 400) << r->body;
    auto created = client.Post("/api/studies/demo_driver/participants",
                               R"({"label": ")" + bad + "\"}", "application/json");
    EXPECT_EQ(created->status, 400) << created->body;
  }
  EXPECT_EQ(TotalRows(), rows);
  // The step is still there to answer.
  EXPECT_EQ(client.Post(submit, R"({"response": {"consent": true}})", "application/json")->status,
            200);
}

TEST_F(SecurityTest, GuessingLinksFromOneAddressIsSlowedDown) {
  httplib::Client client(server_->url());
  const std::string token = Register("PID2");
  // Known tokens do not count.
  for (int i = 0; i < 40; ++i)
    ASSERT_EQ(client.Get("/api/participants/" + token + "/step")->status, 200);
  int not_found = 0;
  std::shared_ptr<httplib::Response> limited;
  for (int i = 0; i < 40 && !limited; ++i) {
    std::string guess = token;
    guess[5] = guess[5] == 'A' ? 'B' : 'A';
    guess[10] = static_cast<char>('a' + i % 26);
    auto r = client.Get("/api/participants/" + guess + "/step");
    if (r->status == 404)
      ++not_found;
    else if (r->status == 429)
      limited = std::make_shared<httplib::Response>(*r);
  }
  EXPECT_EQ(not_found, 30);
  ASSERT_TRUE(limited);
  EXPECT_GT(std::stol(limited->get_header_value("Retry-After")), 0);
  EXPECT_EQ(json::parse(limited->body)["error"]["field"], "token");
  // While limited, this address gets 429 even for a real link; the participant pages and the
  // rest of the API are not affected.
  EXPECT_EQ(client.Get("/api/participants/" + token + "/step")->status, 429);
  EXPECT_EQ(client.Get("/api/studies/demo_driver")->status, 200);
}

TEST_F(SecurityTest, NoTokenOrProlificIdInTheLog) {
  httplib::Client client(server_->url());
  const std::string token = Register("PIDSECRET42");
  client.Get("/p/" + token);
  client.Get("/api/participants/" + token + "/step");
  const std::string log =
      LogWith({"GET /s/demo_driver ", "POST /api/studies/demo_driver/participants ",
               "GET /p/{token} ", "GET /api/participants/{token}/step "});
  EXPECT_NE(log.find("GET /s/demo_driver "), std::string::npos) << log;
  EXPECT_NE(log.find("GET /p/{token} "), std::string::npos) << log;
  EXPECT_NE(log.find("GET /api/participants/{token}/step "), std::string::npos) << log;
  EXPECT_EQ(log.find(token), std::string::npos) << log;
  EXPECT_EQ(log.find("PIDSECRET42"), std::string::npos) << log;
}

}  // namespace
}  // namespace scalestudy::testing
