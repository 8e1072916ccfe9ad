// Registration as a client author reads it in docs/api.md: the reply carries the participant's
// numeric id (the exports' `participant`); a retried registration with the same
// client_request_id returns the same participant instead of a second one; one address may
// register only so many participants per minute (429 with Retry-After).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "api_client.h"
#include "bot/study_bot.h"
#include "store/study_export.h"
#include "study/steps/step_type.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class RegistrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("registration");
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string dir_, db_;
  study::Protocol protocol_;
};

TEST_F(RegistrationTest, ARetriedRegistrationReturnsTheSameParticipant) {
  TestServer server(protocol_, db_, dir_, TestServerOptions{});
  Api api(server.url());
  const std::string path = "/api/studies/demo_driver/participants";
  const std::string id = "Qx3v9-TmK2_aLp0sZr8wNe";  // as the entry page makes them
  Reply first = api.Post(path, json{{"client_request_id", id}, {"label", "pilot"}});
  ASSERT_EQ(first.status, 201) << first.body;
  EXPECT_EQ(first.body["resumed"], false);
  EXPECT_EQ(first.body["participant"], 1);
  Reply again = api.Post(path, json{{"client_request_id", id}, {"label", "pilot"}});
  ASSERT_EQ(again.status, 200) << again.body;
  EXPECT_EQ(again.body["resumed"], true);
  EXPECT_EQ(again.body["token"], first.body["token"]);
  EXPECT_EQ(again.body["participant"], 1);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  // Another id, or none, is another participant; the numeric id is the exports'.
  Reply second = api.Post(path, json{{"client_request_id", id + "x"}});
  EXPECT_EQ(second.body["participant"], 2);
  EXPECT_EQ(api.Post(path, json::object()).body["participant"], 3);
  auto db = store::Database::Open(db_).value();
  const store::Table participants =
      store::ExportParticipants(*db, protocol_.study_id, study::StoredStepKinds()).value();
  const auto column =
      std::find(participants.columns.begin(), participants.columns.end(), "participant") -
      participants.columns.begin();
  EXPECT_EQ(std::get<std::int64_t>(participants.rows[0][column]), 1);
  // A closed study still gives back the registration it made, but takes no new one.
  ASSERT_TRUE(db->Run("UPDATE studies SET is_open = 0").ok());
  EXPECT_EQ(api.Post(path, json{{"client_request_id", id}}).status, 200);
  EXPECT_EQ(api.Post(path, json{{"client_request_id", std::string(22, 'z')}}).status, 403);
  // Only the id's hash is stored.
  db.reset();
  for (const char* suffix : {"", "-wal"}) {
    std::stringstream bytes;
    bytes << std::ifstream(db_ + suffix, std::ios::binary).rdbuf();
    EXPECT_EQ(bytes.str().find(id), std::string::npos) << suffix;
  }
  // Ids that are not random enough to stand for a registration are refused.
  for (const json& bad : {json("short"), json(std::string(65, 'a')), json("spaces are bad ok?"),
                          json(12345678901234567), json::object()}) {
    Reply r = api.Post(path, json{{"client_request_id", bad}});
    EXPECT_EQ(r.status, 422) << bad;
    EXPECT_EQ(r.body["error"]["field"], "client_request_id") << bad;
  }
}

TEST_F(RegistrationTest, OneAddressRegistersOnlySoManyPerMinute) {
  TestServerOptions options;
  options.registrations_per_minute = 3;
  options.behind_proxy = true;
  TestServer server(protocol_, db_, dir_, options);
  httplib::Client client(server.url());
  const std::string path = "/api/studies/demo_driver/participants";
  const httplib::Headers from_a = {{"X-Forwarded-For", "203.0.113.7"}};
  for (int i = 0; i < 3; ++i)
    ASSERT_EQ(client.Post(path, from_a, "{}", "application/json")->status, 201);
  auto limited = client.Post(path, from_a, "{}", "application/json");
  ASSERT_EQ(limited->status, 429);
  EXPECT_GT(std::stol(limited->get_header_value("Retry-After")), 0);
  EXPECT_NE(json::parse(limited->body)["error"]["message"].get<std::string>().find(
                "too many registrations"),
            std::string::npos);
  EXPECT_EQ(CountRows(db_, "participants"), 3);
  // Another address (the last X-Forwarded-For entry, as the proxy appends it) may register.
  EXPECT_EQ(
      client
          .Post(path, {{"X-Forwarded-For", "203.0.113.7, 198.51.100.2"}}, "{}", "application/json")
          ->status,
      201);
  // The participants already in are not affected.
  EXPECT_EQ(client.Get("/api/studies/demo_driver", from_a)->status, 200);
}

// A scripted client (the bots of the README) waits as a 429's Retry-After says instead of giving
// up: a stub registration route answers 429 "wait 1 s" once, then 403 (closed), which ends the
// bot's run.
TEST(BotRegistrationTest, ABotWaitsAsA429SaysAndTriesAgain) {
  httplib::Server stub;
  std::mutex mutex;
  std::vector<std::chrono::steady_clock::time_point> arrivals;
  stub.Post("/api/studies/demo_driver/participants",
            [&](const httplib::Request&, httplib::Response& res) {
              std::lock_guard lock(mutex);
              arrivals.push_back(std::chrono::steady_clock::now());
              if (arrivals.size() == 1) {
                res.status = 429;
                res.set_header("Retry-After", "1");
              } else {
                res.status = 403;
              }
              res.set_content(R"({"error": {"field": "", "message": "stub"}})", "application/json");
            });
  const int port = stub.bind_to_any_port("127.0.0.1");
  std::thread serving([&] { stub.listen_after_bind(); });
  // The socket listens from bind on: a connection waits in its backlog until the loop accepts it.
  bot::BotOptions options;
  options.url = "http://127.0.0.1:" + std::to_string(port);
  options.study = "demo_driver";
  const bot::BotReport report = bot::RunBots(options, SetFor(ShippedProtocol("demo_driver")));
  stub.stop();
  serving.join();
  ASSERT_EQ(arrivals.size(), 2u);
  EXPECT_GE(arrivals[1] - arrivals[0], std::chrono::seconds(1));
  ASSERT_EQ(report.runs.size(), 1u);
  EXPECT_NE(report.runs[0].error.find("status 403"), std::string::npos) << report.runs[0].error;
}

}  // namespace
}  // namespace scalestudy::testing
