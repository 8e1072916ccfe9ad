// The experimenters' routes: every one refuses a missing or wrong admin token and serves the
// right one (Bearer or the login cookie); a generated token is kept only as a hash; the token
// never reaches the request log.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <set>
#include <sstream>

#include "bot/study_bot.h"
#include "export/table_formats.h"
#include "store/migrations.h"
#include "study/admin_auth.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

constexpr char kToken[] = "admin-token-for-the-tests-0123456789";

class AdminTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("admin");
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
    auth_ = study::AdminAuth::Open(db_, kToken, nullptr, [this] {
              return study::WallClock::time_point(std::chrono::milliseconds(now_ms_.load()));
            }).value();
    // The route tests send many wrong Bearer tokens on purpose; their limit has a test of its own
    // (AccountsTest).
    server_ = std::make_unique<TestServer>(protocol_, db_, dir_,
                                           TestServerOptions{.admin = auth_.get(),
                                                             .request_log =
                                                                 [this](const std::string& line) {
                                                                   std::lock_guard lock(log_mutex_);
                                                                   log_ += line + "\n";
                                                                 },
                                                             .bearer_failures_per_minute = 1000});
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  // The sessions' clock (the server's own, for the request log, is the system's).
  std::atomic<std::int64_t> now_ms_{study::WallClock::now().time_since_epoch() /
                                    std::chrono::milliseconds(1)};
  std::unique_ptr<study::AdminAuth> auth_;
  std::unique_ptr<TestServer> server_;
  std::mutex log_mutex_;
  std::string log_;

  // A login session's cookie ("scalestudy_admin=<id>"), as the login form gets it.
  std::string LogIn(httplib::Client& client, const httplib::Headers& headers = {}) {
    auto r = client.Post("/admin/login", headers, std::string("token=") + kToken,
                         "application/x-www-form-urlencoded");
    EXPECT_EQ(r->status, 303);
    const std::string cookie = r->get_header_value("Set-Cookie");
    return cookie.substr(0, cookie.find(';'));
  }
  // The Origin a browser sends from this server's pages.
  std::string Origin() const { return server_->url(); }
};

TEST_F(AdminTest, EveryAdminRouteNeedsTheToken) {
  httplib::Client client(server_->url());
  ASSERT_EQ(client.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
  const std::string base = "/api/admin/studies/demo_driver";
  const std::vector<std::pair<std::string, std::string>> routes = {
      {"GET", "/api/admin/studies"},
      {"GET", base},
      {"POST", base + "/close"},
      {"POST", base + "/open"},
      {"GET", base + "/export.json"},
      {"GET", base + "/export/answers.csv"},
      {"GET", base + "/export/participants_wide.csv"},
      {"GET", base + "/participants"},
      {"GET", base + "/participants/1"},
      {"GET", base + "/summary"},
      {"GET", base + "/prolific_approvals.csv"},
      {"GET", base + "/export/codebook.md"},
      {"GET", base + "/export/dataset_description.json"}};
  const std::vector<httplib::Headers> refused = {
      {},
      {{"Authorization", "Bearer wrong-token-0123456789"}},
      {{"Authorization", std::string("Bearer ") + kToken + "x"}},
      {{"Authorization", std::string("Basic ") + kToken}},
      {{"Cookie", "scalestudy_admin=wrong"}},
      {{"Cookie", std::string("scalestudy_admin=") + kToken}},  // the token is not a session
      {{"Cookie", std::string("other=") + kToken}}};
  const std::string session = LogIn(client);
  for (const auto& [method, path] : routes) {
    for (const auto& headers : refused) {
      auto r = method == "GET" ? client.Get(path, headers)
                               : client.Post(path, headers, "", "application/json");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 401) << method << " " << path;
      EXPECT_EQ(json::parse(r->body)["error"]["field"], "Authorization");
    }
    for (const httplib::Headers& ok :
         {httplib::Headers{{"Authorization", std::string("Bearer ") + kToken}},
          httplib::Headers{{"Cookie", "a=1; " + session}, {"Origin", Origin()}}}) {
      auto r =
          method == "GET" ? client.Get(path, ok) : client.Post(path, ok, "", "application/json");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 200) << method << " " << path << " " << r->body;
    }
  }
  // The token is in no log line.
  std::lock_guard lock(log_mutex_);
  EXPECT_FALSE(log_.empty());
  EXPECT_EQ(log_.find(kToken), std::string::npos) << log_;
}

TEST_F(AdminTest, LoginSetsAnHttpOnlyCookieAndThePageFollowsIt) {
  httplib::Client client(server_->url());
  auto login_page = client.Get("/admin");
  ASSERT_EQ(login_page->status, 200);
  EXPECT_NE(login_page->body.find("action=\"/admin/login\""), std::string::npos);
  auto wrong = client.Post("/admin/login", "token=nope", "application/x-www-form-urlencoded");
  EXPECT_EQ(wrong->status, 303);
  EXPECT_EQ(wrong->get_header_value("Location"), "/admin?login=failed");
  EXPECT_FALSE(wrong->has_header("Set-Cookie"));
  auto right = client.Post("/admin/login", std::string("token=") + kToken,
                           "application/x-www-form-urlencoded");
  ASSERT_EQ(right->status, 303);
  // One cookie per experimenters' path, none for "/": participant pages never receive it.
  ASSERT_EQ(right->get_header_value_count("Set-Cookie"), 2u);
  std::set<std::string> paths;
  for (size_t i = 0; i < 2; ++i) {
    const std::string c = right->get_header_value("Set-Cookie", i);
    EXPECT_NE(c.find("HttpOnly"), std::string::npos);
    EXPECT_NE(c.find("SameSite=Strict"), std::string::npos);
    paths.insert(c.substr(c.find("Path=") + 5, c.find(';', c.find("Path=")) - c.find("Path=") - 5));
  }
  EXPECT_EQ(paths, (std::set<std::string>{"/admin", "/api/admin"}));
  const std::string cookie = right->get_header_value("Set-Cookie");
  const std::string value = cookie.substr(0, cookie.find(';'));
  auto page = client.Get("/admin", {{"Cookie", value}});
  EXPECT_NE(page->body.find("/assets/admin.js"), std::string::npos);
  // Open and close through the API from the dashboard's origin; the participants' view follows.
  const httplib::Headers auth = {{"Cookie", value}, {"Origin", Origin()}};
  EXPECT_EQ(json::parse(client.Post("/api/admin/studies/demo_driver/close", auth, "", "text/plain")
                            ->body)["open"],
            false);
  EXPECT_EQ(json::parse(client.Get("/api/studies/demo_driver")->body)["open"], false);
  EXPECT_EQ(client.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            403);
  EXPECT_EQ(
      json::parse(
          client.Post("/api/admin/studies/demo_driver/open", auth, "", "text/plain")->body)["open"],
      true);
  EXPECT_EQ(client.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
  // The path says what it does: a body that says something else is refused, {} is none.
  for (const char* body : {R"({"open": true})", "[1]", "{\"x\":"}) {
    const auto refused =
        client.Post("/api/admin/studies/demo_driver/close", auth, body, "text/plain");
    EXPECT_EQ(refused->status, 422) << body;
    EXPECT_EQ(json::parse(refused->body)["error"]["field"], "") << refused->body;
  }
  EXPECT_EQ(json::parse(client.Get("/api/studies/demo_driver")->body)["open"], true);
  EXPECT_EQ(client.Post("/api/admin/studies/demo_driver/open", auth, "{}", "text/plain")->status,
            200);
  auto status = json::parse(client.Get("/api/admin/studies/demo_driver", auth)->body);
  EXPECT_EQ(status["participants"], 1);
  // The downloads are the export's tables.
  auto csv = client.Get("/api/admin/studies/demo_driver/export/participants.csv?bom=1", auth);
  ASSERT_EQ(csv->status, 200);
  EXPECT_EQ(csv->body.substr(0, 3), "\xEF\xBB\xBF");
  EXPECT_NE(csv->get_header_value("Content-Disposition").find("attachment"), std::string::npos);
  auto all = json::parse(client.Get("/api/admin/studies/demo_driver/export.json", auth)->body);
  EXPECT_EQ(all["participants"].size(), 1u);
  EXPECT_EQ(client.Get("/api/admin/studies/demo_driver/export/nothing.csv", auth)->status, 404);
  // The study lists its export's files (the dashboard's downloads), each one served: every
  // table of export.json, the wide one and the kinds' own tables included.
  std::vector<std::string> listed = status["export_tables"], exported;
  for (const auto& [name, rows] : all.items()) exported.push_back(name);
  EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()),
            std::set<std::string>(exported.begin(), exported.end()));
  EXPECT_EQ(listed.size(), exported.size());
  for (const char* name : {"participants_wide", "practice_answers", "protocol_versions", "study"})
    EXPECT_NE(std::find(listed.begin(), listed.end(), name), listed.end()) << name;
  for (const std::string& name : listed)
    EXPECT_EQ(client.Get("/api/admin/studies/demo_driver/export/" + name + ".csv", auth)->status,
              200)
        << name;
}

TEST_F(AdminTest, DeletingAParticipantNeedsTheTokenAndRemovesOnlyThem) {
  httplib::Client client(server_->url());
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(
        client.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
        201);
  const std::string path = "/api/admin/studies/demo_driver/participants/1";
  EXPECT_EQ(client.Delete(path)->status, 401);
  EXPECT_EQ(client.Delete(path, {{"Authorization", "Bearer wrong-token-0123456789"}})->status, 401);
  EXPECT_EQ(CountRows(db_, "participants"), 2);
  const httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  EXPECT_EQ(client.Delete(path, auth, R"({"dry_run": true})", "application/json")->status, 422);
  EXPECT_EQ(CountRows(db_, "participants"), 2);
  EXPECT_EQ(client.Delete(path, auth)->status, 200);
  EXPECT_EQ(client.Delete(path, auth)->status, 404);  // already gone
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  EXPECT_EQ(CountRows(db_, "steps"), 1);  // the other participant's consent step
  EXPECT_EQ(CountRows(db_, "deletions"), 1);
  // A path that is no participant id is an unknown participant, named, and deletes nothing:
  // not "no such route", and "0002" is not participant 2.
  for (const char* id :
       {"1%20OR%201=1", "-2", "+2", "2.0", "2e0", "0x2", "0002", "0", "1234567890123456789", "x"}) {
    for (const bool remove : {false, true}) {
      const std::string at = "/api/admin/studies/demo_driver/participants/" + std::string(id);
      const auto reply = remove ? client.Delete(at, auth) : client.Get(at, auth);
      ASSERT_TRUE(reply) << id;
      EXPECT_EQ(reply->status, 404) << id;
      EXPECT_EQ(json::parse(reply->body)["error"]["field"], "participant") << id << reply->body;
    }
  }
  EXPECT_EQ(client.Get("/api/admin/studies/demo_driver/participants/2", auth)->status, 200);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
}

// Prolific's bulk approval: the completed participants' Prolific ids, one per line, in
// registration order; not the one still answering, and none the exclusion rules leave out (the
// summary lists those with their reasons).
TEST_F(AdminTest, ProlificApprovalsAreTheCompletedParticipantsTheRulesKeep) {
  // The demo with Prolific ids stored (the bots send them), served by `text`.
  json text = json::parse(protocol_.source_text);
  text["trajectories"]["features"] = protocol_.trajectories.features;
  text["trajectories"]["videos"] = protocol_.trajectories.videos;
  text["participants"]["store_recruitment_ids"] = true;
  auto serve = [&] {
    server_.reset();
    protocol_ = study::ParseProtocol(text.dump(), "p.json").value();
    server_ = std::make_unique<TestServer>(
        protocol_, db_, dir_,
        TestServerOptions{.admin = auth_.get(), .bearer_failures_per_minute = 1000});
  };
  serve();
  httplib::Client client(server_->url());
  const httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  bot::BotOptions bots{server_->url(), "demo_driver", 2, 1, 3};
  ASSERT_EQ(bot::RunBots(bots, SetFor(protocol_)).completed, 2);
  bots.participants = 1;
  bots.max_steps = 6;
  bots.seed = 9;
  bot::RunBots(bots, SetFor(protocol_));
  auto approvals = client.Get("/api/admin/studies/demo_driver/prolific_approvals.csv", auth);
  ASSERT_EQ(approvals->status, 200) << approvals->body;
  EXPECT_EQ(approvals->get_header_value("Content-Type"), "text/csv; charset=utf-8");
  std::vector<std::string> completed;
  {
    auto db = store::Database::Open(db_).value();
    auto s = db->Prepare(
                   "SELECT prolific_pid FROM participants WHERE status = 'completed' "
                   "ORDER BY id")
                 .value();
    while (s.Step().value()) completed.push_back(s.ColumnText(0));
  }
  ASSERT_EQ(completed.size(), 2u);
  EXPECT_FALSE(completed[0].empty());
  EXPECT_EQ(approvals->body, completed[0] + "\r\n" + completed[1] + "\r\n");
  // A protocol that excludes bots approves none of them, and its summary says why.
  text["analysis"] = {{"comparisons",
                       {{{"id", "h1"},
                         {"hypothesis", "scale beats soft choice"},
                         {"measure", "log_likelihood"},
                         {"a", "scale_information"},
                         {"b", "soft_information"}}}},
                      {"exclusions", {{"labels", {"bot"}}}}};
  serve();
  httplib::Client again(server_->url());
  auto none = again.Get("/api/admin/studies/demo_driver/prolific_approvals.csv", auth);
  ASSERT_EQ(none->status, 200) << none->body;
  EXPECT_EQ(none->body, "");
  const json summary = json::parse(again.Get("/api/admin/studies/demo_driver/summary", auth)->body);
  ASSERT_EQ(summary["excluded"].size(), 2u);
  EXPECT_EQ(summary["excluded"][0]["reasons"][0], "labelled 'bot'");
  EXPECT_EQ(summary["participants"], 0);
  EXPECT_EQ(summary["planned"][0]["id"], "h1");
}

TEST_F(AdminTest, DashboardDataFollowsTheStudy) {
  httplib::Client client(server_->url());
  const httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  bot::BotOptions bots{server_->url(), "demo_driver", 2, 2, 3};
  ASSERT_EQ(bot::RunBots(bots, SetFor(protocol_)).completed, 2);
  bots.participants = 1;
  bots.max_steps = 6;
  bots.seed = 9;
  bot::RunBots(bots, SetFor(protocol_));
  auto get = [&](const std::string& path) {
    auto r = client.Get("/api/admin/studies/demo_driver" + path, auth);
    EXPECT_EQ(r->status, 200) << path << " " << r->body;
    return json::parse(r->body);
  };
  json list = get("/participants");
  ASSERT_EQ(list["participants"].size(), 3u);
  EXPECT_EQ(list["counts"]["completed"], 2);
  EXPECT_EQ(list["counts"]["in_progress"], 1);
  const json& partial = list["participants"][2];
  EXPECT_EQ(partial["status"], "in_progress");
  EXPECT_EQ(partial["current_kind"], "query");
  EXPECT_LT(partial["current_step"].get<int>(), partial["steps_total"].get<int>() - 1);
  {
    auto db = store::Database::Open(db_).value();
    auto s = db->Query(
                   "SELECT COUNT(*) FROM answers a JOIN steps s ON s.id = a.step_id "
                   "WHERE s.participant_id = ?",
                   partial["id"].get<std::int64_t>())
                 .value();
    ASSERT_TRUE(s.Step().value());
    EXPECT_EQ(partial["answers"], s.ColumnInt(0));
  }
  EXPECT_EQ(partial["steps_total"], list["participants"][0]["steps_total"]);
  EXPECT_EQ(partial["block_order"].size(), 3u);

  // A completed participant: every answer, and a posterior history per learning block whose
  // last entry is the stored summary after the block's last answer.
  const json detail = get("/participants/1");
  EXPECT_EQ(detail["answers"].size(), 15u);
  EXPECT_EQ(detail["ratings"].size(), 2u);
  // The list's fields are all there (api.md: "the same fields"), and the attention check (the
  // demo's validation block has one) with its answer.
  for (const auto& [key, value] : list["participants"][0].items())
    EXPECT_TRUE(detail.contains(key)) << key;
  // The post-survey as answered: the demo's one free-text field.
  ASSERT_EQ(detail["post_survey"].size(), 1u);
  ASSERT_TRUE(detail["post_survey"][0].is_object());
  EXPECT_EQ(detail["post_survey"][0].size(), protocol_.post_survey.size());
  ASSERT_EQ(detail["attention_checks"]["checks"].size(), 1u);
  const json& check = detail["attention_checks"]["checks"][0];
  EXPECT_EQ(check["block_id"], "validation");
  EXPECT_EQ(check["index"], 0);
  EXPECT_TRUE(check["value"].is_number());
  EXPECT_EQ(check["passed"].get<bool>() ? 1 : 0, detail["attention_checks"]["passed"]);
  ASSERT_EQ(detail["learning_blocks"].size(), 2u);
  EXPECT_EQ(detail["features"].size(), static_cast<size_t>(SetFor(protocol_).dimension()));
  for (const json& block : detail["learning_blocks"]) {
    ASSERT_EQ(block["history"].size(), 5u);
    const json& last = block["history"][4];
    EXPECT_EQ(last["answers"], 5);
    EXPECT_EQ(last["mean_w"].size(), detail["features"].size());
    for (const json& sd : last["sd_w"]) {
      EXPECT_GT(sd.get<double>(), 0.0);
      EXPECT_LT(sd.get<double>(), 1.0);
    }
    bool found = false;
    for (const json& a : detail["answers"])
      found |= a["block_id"] == block["block_id"] && a["query_index"] == 4;
    EXPECT_TRUE(found);
  }
  EXPECT_EQ(client.Get("/api/admin/studies/demo_driver/participants/99", auth)->status, 404);
  EXPECT_EQ(client.Get("/api/admin/studies/other/participants", auth)->status, 404);

  // The summary: the completed participants' measures per condition.
  const json summary = get("/summary");
  EXPECT_EQ(summary["participants"], 2);
  ASSERT_EQ(summary["conditions"].size(), 2u);
  for (const json& c : summary["conditions"]) {
    EXPECT_EQ(c["validation_log_likelihood"]["n"], 2);
    EXPECT_LT(c["validation_log_likelihood"]["mean"].get<double>(), 0.0);
    EXPECT_EQ(c["rating"]["n"], 2);
  }
  // Deleting one: gone from the list, counted as deleted, out of the summary.
  ASSERT_EQ(client.Delete("/api/admin/studies/demo_driver/participants/1", auth)->status, 200);
  list = get("/participants");
  EXPECT_EQ(list["participants"].size(), 2u);
  EXPECT_EQ(list["counts"]["deleted_by_admin"], 1);
  EXPECT_EQ(get("/summary")["participants"], 1);
}

// The admin token is taken only from the login form's body; wrong ones from one address are
// limited; the cookie is a random session id (not the token), stored hashed, revoked by logout
// and expired after 12 hours.
TEST_F(AdminTest, LoginGivesARevocableExpiringSessionNotTheToken) {
  httplib::Client client(server_->url());
  auto in_url = client.Post(std::string("/admin/login?token=") + kToken, "",
                            "application/x-www-form-urlencoded");
  EXPECT_EQ(in_url->status, 400);
  EXPECT_EQ(json::parse(in_url->body)["error"]["field"], "token");
  EXPECT_FALSE(in_url->has_header("Set-Cookie"));
  const std::string session = LogIn(client);
  const std::string id = session.substr(session.find('=') + 1);
  EXPECT_TRUE(study::LooksLikeToken(id)) << id;
  EXPECT_EQ(session.find(kToken), std::string::npos);
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT id_sha256 FROM admin_sessions").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnText(0), study::Sha256Hex(id));  // only the hash is kept
  const std::string state = "/api/admin/studies/demo_driver";
  EXPECT_EQ(client.Get(state, {{"Cookie", session}})->status, 200);
  // Another login is another session; logging out ends this one on the server.
  const std::string other = LogIn(client);
  EXPECT_NE(other, session);
  auto logout = client.Post("/admin/logout", {{"Cookie", session}, {"Origin", Origin()}}, "",
                            "application/x-www-form-urlencoded");
  EXPECT_EQ(logout->status, 303);
  EXPECT_NE(logout->get_header_value("Set-Cookie").find("Max-Age=0"), std::string::npos);
  EXPECT_EQ(client.Get(state, {{"Cookie", session}})->status, 401);  // even if sent again
  EXPECT_EQ(client.Get(state, {{"Cookie", other}})->status, 200);
  // Twelve hours later the other one has expired.
  now_ms_ += 12LL * 3600 * 1000 - 1000;
  EXPECT_EQ(client.Get(state, {{"Cookie", other}})->status, 200);
  now_ms_ += 1000;
  EXPECT_EQ(client.Get(state, {{"Cookie", other}})->status, 401);
}

TEST_F(AdminTest, BehindAnHttpsProxyTheCookieIsSecureAndTheOriginHttps) {
  server_.reset();
  TestServerOptions options;
  options.admin = auth_.get();
  options.behind_proxy = true;
  server_ = std::make_unique<TestServer>(protocol_, db_, dir_, options);
  httplib::Client client(server_->url());
  const httplib::Headers https = {{"X-Forwarded-Proto", "https"}};
  auto login = client.Post("/admin/login", https, std::string("token=") + kToken,
                           "application/x-www-form-urlencoded");
  ASSERT_EQ(login->status, 303);
  ASSERT_EQ(login->get_header_value_count("Set-Cookie"), 2u);
  for (size_t i = 0; i < 2; ++i)
    EXPECT_NE(login->get_header_value("Set-Cookie", i).find("; Secure"), std::string::npos);
  const std::string cookie = login->get_header_value("Set-Cookie");
  const std::string session = cookie.substr(0, cookie.find(';'));
  // The participants reach it as https://host: that is the origin a change must come from.
  const std::string host = "127.0.0.1:" + std::to_string(server_->port());
  const std::string close = "/api/admin/studies/demo_driver/close";
  auto from_http = client.Post(
      close, {{"Cookie", session}, {"X-Forwarded-Proto", "https"}, {"Origin", "http://" + host}},
      "", "application/json");
  EXPECT_EQ(from_http->status, 403);
  auto from_https = client.Post(
      close, {{"Cookie", session}, {"X-Forwarded-Proto", "https"}, {"Origin", "https://" + host}},
      "", "application/json");
  EXPECT_EQ(from_https->status, 200);
  // Plain http through the proxy (or no proxy header): no Secure, which the browser would drop.
  auto plain = client.Post("/admin/login", std::string("token=") + kToken,
                           "application/x-www-form-urlencoded");
  EXPECT_EQ(plain->get_header_value("Set-Cookie").find("Secure"), std::string::npos);
}

TEST_F(AdminTest, WithoutAProxyAForwardedProtoIsIgnored) {
  httplib::Client client(server_->url());
  auto login = client.Post("/admin/login", {{"X-Forwarded-Proto", "https"}},
                           std::string("token=") + kToken, "application/x-www-form-urlencoded");
  ASSERT_EQ(login->status, 303);
  EXPECT_EQ(login->get_header_value("Set-Cookie").find("Secure"), std::string::npos);
}

TEST_F(AdminTest, WrongAdminTokensFromOneAddressAreLimited) {
  httplib::Client client(server_->url());
  for (int i = 0; i < 10; ++i) {
    auto wrong = client.Post("/admin/login", "token=wrong-" + std::to_string(i),
                             "application/x-www-form-urlencoded");
    ASSERT_EQ(wrong->status, 303) << i;
    EXPECT_EQ(wrong->get_header_value("Location"), "/admin?login=failed");
  }
  // Now even the right token waits for the rest of the minute.
  auto limited = client.Post("/admin/login", std::string("token=") + kToken,
                             "application/x-www-form-urlencoded");
  EXPECT_EQ(limited->status, 429);
  EXPECT_GT(std::stol(limited->get_header_value("Retry-After")), 0);
  EXPECT_FALSE(limited->has_header("Set-Cookie"));
  // The API with the token itself is not affected.
  EXPECT_EQ(client
                .Get("/api/admin/studies/demo_driver",
                     {{"Authorization", std::string("Bearer ") + kToken}})
                ->status,
            200);
}

// With the cookie, a change must come from this server's own pages (Origin, else Referer), so
// another site cannot make an experimenter's browser close the study or delete data. Reads and
// the Bearer token are not affected.
TEST_F(AdminTest, CookieChangesMustComeFromTheServersOwnOrigin) {
  httplib::Client client(server_->url());
  ASSERT_EQ(client.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
  const std::string session = LogIn(client);
  const std::string close = "/api/admin/studies/demo_driver/close";
  const std::string remove = "/api/admin/studies/demo_driver/participants/1";
  for (const httplib::Headers& refused :
       {httplib::Headers{{"Cookie", session}},
        httplib::Headers{{"Cookie", session}, {"Origin", "http://evil.test"}},
        httplib::Headers{{"Cookie", session}, {"Origin", "null"}},
        httplib::Headers{{"Cookie", session}, {"Referer", "http://evil.test/admin"}},
        httplib::Headers{{"Cookie", session}, {"Origin", Origin() + ".evil.test"}}}) {
    auto r = client.Post(close, refused, "", "text/plain");
    EXPECT_EQ(r->status, 403) << r->body;
    EXPECT_EQ(json::parse(r->body)["error"]["field"], "Origin");
    EXPECT_EQ(client.Delete(remove, refused)->status, 403);
    EXPECT_EQ(client.Post("/admin/logout", refused, "", "text/plain")->status, 403);
  }
  EXPECT_EQ(json::parse(client.Get("/api/studies/demo_driver")->body)["open"], true);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  EXPECT_EQ(client.Get("/api/admin/studies/demo_driver", {{"Cookie", session}})->status, 200);
  EXPECT_EQ(
      client.Post(close, {{"Cookie", session}, {"Referer", Origin() + "/admin"}}, "", "text/plain")
          ->status,
      200);
  EXPECT_EQ(client
                .Post("/api/admin/studies/demo_driver/open",
                      {{"Authorization", std::string("Bearer ") + kToken}}, "", "text/plain")
                ->status,
            200);
  // The dashboard page sends its origin with its requests (it has no secret in its address).
  auto page = client.Get("/admin", {{"Cookie", session}});
  EXPECT_EQ(page->get_header_value_count("Referrer-Policy"), 1u);
  EXPECT_EQ(page->get_header_value("Referrer-Policy"), "same-origin");
}

TEST(AdminAuthTest, AGeneratedTokenIsKeptOnlyAsAHash) {
  const std::string dir = TempDir("admin_auth"), path = dir + "/a.sqlite3";
  std::string generated;
  {
    auto db = store::Database::Open(path).value();
    ASSERT_TRUE(store::Migrate(*db).ok());
    const auto auth = study::AdminAuth::Open(path, std::nullopt, &generated).value();
    ASSERT_TRUE(study::LooksLikeToken(generated));
    EXPECT_TRUE(auth->CheckToken(generated));
    EXPECT_FALSE(auth->CheckToken(generated.substr(1)));
    EXPECT_FALSE(auth->CheckToken(""));
    // A second start: no new token, the first still works.
    std::string again;
    const auto second = study::AdminAuth::Open(path, std::nullopt, &again).value();
    EXPECT_TRUE(again.empty());
    EXPECT_TRUE(second->CheckToken(generated));
    auto row = db->Prepare("SELECT token_sha256 FROM admin_tokens").value();
    ASSERT_TRUE(row.Step().value());
    EXPECT_EQ(row.ColumnText(0), study::Sha256Hex(generated));
    EXPECT_FALSE(row.Step().value());
    EXPECT_FALSE(study::AdminAuth::Open(path, std::string("short"), nullptr).ok());
  }
  for (const char* suffix : {"", "-wal"}) {  // the token itself is nowhere in the files
    std::ifstream in(path + suffix, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    EXPECT_EQ(bytes.str().find(generated), std::string::npos) << suffix;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
