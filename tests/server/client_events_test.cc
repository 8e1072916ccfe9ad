// POST /api/participants/{token}/events from outside, as docs/api.md describes it: a batch is
// stored once however often it is sent, every bad field is named, the per-participant cap holds,
// and the export has the events with their step and times.
#include "study/client_events.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "api_client.h"
#include "store/database.h"
#include "store/study_export.h"
#include "study/steps/step_type.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class ClientEventsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    db_ = dir_ + "/study.sqlite3";
    server_ = std::make_unique<TestServer>(ShippedProtocol("demo_driver"), db_, dir_);
    api_ = std::make_unique<Api>(server_->url());
    token_ = api_->Post("/api/studies/demo_driver/participants", json::object()).body["token"];
    step_ = api_->Get("/api/participants/" + token_ + "/step").body["id"];
  }
  void TearDown() override {
    api_.reset();
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  Reply Send(const json& body, const std::string& token = "") {
    return api_->Post("/api/participants/" + (token.empty() ? token_ : token) + "/events", body);
  }
  json Event(int seq, const std::string& type = "sync") {
    return {{"type", type},
            {"step", step_},
            {"at", 1797000000000.0 + seq},
            {"seq", seq},
            {"detail", {{"video", "A"}}}};
  }

  std::string dir_, db_, token_, step_;
  std::unique_ptr<TestServer> server_;
  std::unique_ptr<Api> api_;
};

TEST_F(ClientEventsTest, ABatchSentTwiceIsStoredOnce) {
  const json batch = {{"tab", "tab-1"}, {"events", {Event(1), Event(2, "replay")}}};
  Reply r = Send(batch);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.body["stored"], 2);
  r = Send(batch);  // a beacon, then the same batch again
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.body["stored"], 0);
  // Another tab's sequence numbers are its own.
  EXPECT_EQ(Send({{"tab", "tab-2"}, {"events", {Event(1)}}}).body["stored"], 1);
  EXPECT_EQ(CountRows(db_, "client_events"), 3);

  auto db = store::Database::Open(db_).value();
  const store::Table events =
      store::ExportClientEvents(*db, "demo_driver", study::StoredStepKinds()).value();
  ASSERT_EQ(events.rows.size(), 3u);
  auto cell = [&](size_t row, const std::string& column) {
    const auto at = std::find(events.columns.begin(), events.columns.end(), column);
    EXPECT_NE(at, events.columns.end()) << column;
    return events.rows[row][static_cast<size_t>(at - events.columns.begin())];
  };
  EXPECT_EQ(std::get<std::string>(cell(0, "kind")), "sync");
  EXPECT_EQ(std::get<std::string>(cell(1, "kind")), "replay");
  EXPECT_EQ(std::get<std::string>(cell(0, "step_kind")), "consent");
  EXPECT_EQ(std::get<std::int64_t>(cell(0, "step_index")), 0);
  EXPECT_EQ(std::get<std::string>(cell(0, "tab")), "tab-1");
  EXPECT_EQ(std::get<std::int64_t>(cell(1, "seq")), 2);
  // 1797000000001 ms after 1970: the browser's time as UTC text, to the millisecond, and as the
  // integer the codebook says (the column is REAL: it was written as 1.797000000001e+12).
  EXPECT_EQ(std::get<std::string>(cell(0, "client_time")).substr(0, 23), "2026-12-11T14:40:00.001");
  EXPECT_EQ(cell(0, "client_time_ms"), store::Cell(std::int64_t{1797000000001}));
  EXPECT_EQ(std::get<std::string>(cell(0, "payload")), R"({"video":"A"})");
}

TEST_F(ClientEventsTest, EveryBadFieldIsNamed) {
  const std::vector<std::pair<json, std::string>> cases = {
      {json::array(), ""},
      {{{"events", {Event(1)}}}, "tab"},
      {{{"tab", "has space"}, {"events", {Event(1)}}}, "tab"},
      {{{"tab", std::string(65, 'x')}, {"events", {Event(1)}}}, "tab"},
      {{{"tab", "t"}, {"events", json::array()}}, "events"},
      {{{"tab", "t"}, {"events", "sync"}}, "events"},
      {{{"tab", "t"}, {"events", {Event(1, "keylogger")}}}, "events[0].type"},
      {{{"tab", "t"}, {"events", {Event(1), 7}}}, "events[1]"},
      {{{"tab", "t"}, {"events", {json{{"type", "sync"}, {"at", 1}, {"seq", 0}}}}},
       "events[0].seq"},
      {{{"tab", "t"}, {"events", {json{{"type", "sync"}, {"at", "now"}, {"seq", 1}}}}},
       "events[0].at"},
      // Past year 9999: no time the export could write (1e300 was stored and exported as is).
      {{{"tab", "t"}, {"events", {json{{"type", "sync"}, {"at", 1e300}, {"seq", 1}}}}},
       "events[0].at"},
      {{{"tab", "t"}, {"events", {json{{"type", "sync"}, {"at", 253402300800000.0}, {"seq", 1}}}}},
       "events[0].at"},
      {{{"tab", "t"}, {"events", {json{{"type", "sync"}, {"at", 1}, {"seq", 1}, {"x", 1}}}}},
       "events[0].x"},
      {{{"tab", "t"},
        {"events",
         {json{{"type", "sync"},
               {"at", 1},
               {"seq", 1},
               {"detail", {{"s", std::string(2000, 'x')}}}}}}},
       "events[0].detail"},
  };
  for (const auto& [body, field] : cases) {
    Reply r = Send(body);
    EXPECT_EQ(r.status, 422) << body.dump().substr(0, 200);
    EXPECT_EQ(r.body["error"]["field"], field) << r.body;
  }
  json many = json::array();
  for (int i = 1; i <= study::kMaxClientEventsPerBatch + 1; ++i) many.push_back(Event(i));
  EXPECT_EQ(Send({{"tab", "t"}, {"events", many}}).body["error"]["field"], "events");
  EXPECT_EQ(api_->Post("/api/participants/" + token_ + "/events", std::string("{\"tab\":")).status,
            400);
  EXPECT_EQ(Send({{"tab", "t"}, {"events", {Event(1)}}}, std::string(32, 'A')).status, 404);
  EXPECT_EQ(CountRows(db_, "client_events"), 0);  // nothing of a refused batch is stored
}

// A step id that is not this participant's is stored as no step, never as another's.
TEST_F(ClientEventsTest, AnotherParticipantsStepIsNotLinked) {
  const std::string other =
      api_->Post("/api/studies/demo_driver/participants", json::object()).body["token"];
  const std::string their_step = api_->Get("/api/participants/" + other + "/step").body["id"];
  json event = Event(1);
  event["step"] = their_step;
  ASSERT_EQ(Send({{"tab", "t"}, {"events", {event}}}).status, 200);
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT step_id IS NULL FROM client_events").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnInt(0), 1);
}

TEST_F(ClientEventsTest, AParticipantHasACap) {
  int seq = 0;
  for (int batch = 0;
       batch < study::kMaxClientEventsPerParticipant / study::kMaxClientEventsPerBatch; ++batch) {
    json events = json::array();
    for (int i = 0; i < study::kMaxClientEventsPerBatch; ++i) events.push_back(Event(++seq));
    ASSERT_EQ(Send({{"tab", "t"}, {"events", events}}).status, 200) << batch;
  }
  Reply r = Send({{"tab", "t"}, {"events", {Event(++seq)}}});
  EXPECT_EQ(r.status, 429) << r.body;
  EXPECT_EQ(r.body["error"]["field"], "events");
  EXPECT_EQ(CountRows(db_, "client_events"), study::kMaxClientEventsPerParticipant);
}

}  // namespace
}  // namespace scalestudy::testing
