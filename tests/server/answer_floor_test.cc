// A double click must not answer the next question unseen: the server refuses an answer to a
// query that arrives sooner than the protocol's min_answer_ms after the query was served (409
// with the current step, nothing stored), by its own clock, also after a restart; and the step
// tells the page how long to hold its controls (min_exposure_ms).
#include <gtest/gtest.h>

#include <atomic>

#include "api_client.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class AnswerFloorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("answer_floor");
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
    options_.min_answer_ms = std::nullopt;  // the protocol's: 300 ms
    options_.clock = [this] {
      return study::WallClock::time_point(std::chrono::milliseconds(now_ms_.load()));
    };
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::map<std::string, std::int64_t> Counts() {
    std::map<std::string, std::int64_t> counts;
    for (const char* table : {"steps", "answers", "posterior_snapshots"})
      counts[table] = CountRows(db_, table);
    return counts;
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  TestServerOptions options_;
  std::atomic<std::int64_t> now_ms_{1'800'000'000'000};  // the injected wall clock
};

TEST_F(AnswerFloorTest, AnswersSoonerThanMinAnswerMsAreRefusedAndNothingIsStored) {
  auto server = std::make_unique<TestServer>(protocol_, db_, dir_, options_);
  Api api(server->url());
  const std::string token =
      api.Post("/api/studies/demo_driver/participants", json::object()).body["token"];
  json step = api.Get("/api/participants/" + token + "/step").body;
  auto answer = [&](const json& s, const json& body) {
    return api.Post("/api/participants/" + token + "/steps/" + s["id"].get<std::string>(), body);
  };
  // Steps other than queries have no floor.
  while (step["kind"] != "query") {
    Reply r = answer(step, ValidAnswer(protocol_, step));
    ASSERT_EQ(r.status, 200) << r.body;
    step = r.body["next"];
  }
  EXPECT_EQ(step["query"]["min_answer_ms"], 300);
  EXPECT_EQ(step["query"]["feedback"]["min_exposure_ms"], 1000);
  const std::int64_t shown = now_ms_;  // the clock stands still unless the test moves it
  const auto before = Counts();
  for (const int after_ms : {0, 150, 299}) {
    now_ms_ = shown + after_ms;
    Reply early = answer(step, ValidAnswer(protocol_, step, 0.3));
    ASSERT_EQ(early.status, 409) << after_ms << " " << early.body;
    EXPECT_EQ(early.body["error"]["field"], "response");
    EXPECT_NE(early.body["error"]["message"].get<std::string>().find(
                  "answered " + std::to_string(after_ms) + " ms after"),
              std::string::npos)
        << early.body;
    EXPECT_NE(early.body["error"]["message"].get<std::string>().find("sooner than 300 ms"),
              std::string::npos)
        << early.body;
    EXPECT_EQ(early.body["current"]["id"], step["id"]);  // the same question, to look at again
    EXPECT_EQ(Counts(), before);
  }
  now_ms_ = shown + 300;
  const json first_answer = ValidAnswer(protocol_, step, 0.3);
  Reply taken = answer(step, first_answer);
  ASSERT_EQ(taken.status, 200) << taken.body;
  const json next = taken.body["next"];
  ASSERT_EQ(next["kind"], "query");
  // A retry of an acknowledged answer is not "too soon": the same reply.
  Reply retried = answer(step, first_answer);
  EXPECT_EQ(retried.status, 200);
  EXPECT_EQ(retried.body["next"]["id"], next["id"]);

  // After a restart the floor comes from the stored time the query was served.
  server.reset();
  server = std::make_unique<TestServer>(protocol_, db_, dir_, options_);
  Api again(server->url());
  const std::int64_t next_shown = now_ms_;
  now_ms_ = next_shown + 100;
  Reply early = again.Post("/api/participants/" + token + "/steps/" + next["id"].get<std::string>(),
                           ValidAnswer(protocol_, next));
  EXPECT_EQ(early.status, 409) << early.body;
  now_ms_ = next_shown + 300;
  EXPECT_EQ(again
                .Post("/api/participants/" + token + "/steps/" + next["id"].get<std::string>(),
                      ValidAnswer(protocol_, next))
                .status,
            200);
}

}  // namespace
}  // namespace scalestudy::testing
