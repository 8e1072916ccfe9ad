// The study server end to end: the real HTTP server on a loopback port, a temporary database, and
// clients speaking the JSON API (bots and hand-written requests).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "api_client.h"
#include "bot/study_bot.h"
#include "learner/metrics.h"
#include "store/stores.h"
#include "study/step_plan.h"
#include "study/steps/step_type.h"
#include "study/study_learner.h"
#include "study/token.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class StudyApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    db_ = dir_ + "/study.sqlite3";
    protocol_ = ShippedProtocol("demo_driver");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  void Start() { server_ = std::make_unique<TestServer>(protocol_, db_, dir_); }

  std::string NewParticipant(Api& api, const json& body = json::object()) {
    Reply r = api.Post("/api/studies/" + protocol_.study_id + "/participants", body);
    EXPECT_EQ(r.status, 201) << r.body;
    return r.body["token"];
  }
  json Step(Api& api, const std::string& token) {
    Reply r = api.Get("/api/participants/" + token + "/step");
    EXPECT_EQ(r.status, 200) << r.body;
    return r.body;
  }
  Reply Answer(Api& api, const std::string& token, const json& step, const json& body) {
    return api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(), body);
  }
  // Answers validly until `stop(step)`; returns that step.
  json AdvanceUntil(Api& api, const std::string& token,
                    const std::function<bool(const json&)>& stop) {
    json step = Step(api, token);
    while (!stop(step) && step["kind"] != "complete") {
      Reply r = Answer(api, token, step, ValidAnswer(protocol_, step));
      EXPECT_EQ(r.status, 200) << r.body;
      step = r.body["next"];
    }
    return step;
  }
  static bool IsQuery(const json& step, const std::string& feedback, int index = 0,
                      const std::string& role = "learning") {
    return step["kind"] == "query" && step["query"]["feedback"]["type"] == feedback &&
           step["query"]["index"] == index && step["query"]["block"]["role"] == role;
  }
  // Every table's row count, to check that a rejected request stored nothing.
  std::map<std::string, std::int64_t> AllCounts() {
    std::map<std::string, std::int64_t> counts;
    for (const char* table :
         {"participants", "steps", "queries", "answers", "ratings", "surveys", "quiz_attempts",
          "posterior_snapshots", "block_assignments", "attention_checks"})
      counts[table] = CountRows(db_, table);
    return counts;
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  std::unique_ptr<TestServer> server_;
};

// Plays every shipped protocol with bots from start to completion and checks the step sequence
// against the protocol's plan and the stored rows against it.
class ShippedProtocolTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedProtocolTest, BotsCompleteTheStudyAsTheProtocolDefines) {
  const study::Protocol protocol = ShippedProtocol(GetParam());
  const std::string dir = TempDir(std::string("shipped_") + GetParam());
  const std::string db = dir + "/study.sqlite3";
  const int bots = 4;
  {
    TestServer server(protocol, db, dir);
    bot::BotOptions options{server.url(), protocol.study_id, bots, 2, 7};
    const bot::BotReport report = bot::RunBots(options, SetFor(protocol));
    EXPECT_EQ(report.completed, bots) << bot::FormatReport(report);
    EXPECT_TRUE(report.errors.empty()) << bot::FormatReport(report);

    auto connection = store::Database::Open(db).value();
    store::ParticipantStore store(*connection);
    for (const auto& run : report.runs) {
      auto participant = store.FindParticipantByTokenHash(study::Sha256Hex(run.token)).value();
      ASSERT_TRUE(participant.has_value());
      EXPECT_EQ(participant->status, study::ParticipantStatus::kCompleted);
      const auto order = store.LoadBlockOrder(participant->id).value();
      EXPECT_EQ(order, study::BlockOrder(protocol, participant->counterbalance_slot));
      std::vector<std::string> expected, seen;
      for (const auto& s : study::PlanSteps(protocol, order))  // as the pages are told
        expected.push_back(std::string(study::ToString(study::StepTypeFor(s.kind).shown_as())));
      for (const auto& kind : run.kinds)  // quiz retries repeat the quiz step
        if (seen.empty() || !(kind == "quiz" && seen.back() == "quiz")) seen.push_back(kind);
      EXPECT_EQ(seen, expected);
    }
  }
  int queries = 0, learning_blocks = 0, attention_checks = 0;
  for (const auto& b : protocol.blocks) {
    queries += b.queries;
    learning_blocks += b.role == study::BlockRole::kLearning;
    attention_checks += static_cast<int>(b.attention_checks.size());
  }
  // Attention checks are stored on their own, never as answers (which are learned from).
  EXPECT_EQ(CountRows(db, "attention_checks"), bots * attention_checks);
  EXPECT_EQ(CountRows(db, "participants"), bots);
  EXPECT_EQ(CountRows(db, "answers"), bots * queries);
  EXPECT_EQ(CountRows(db, "ratings"), bots * learning_blocks);
  EXPECT_EQ(CountRows(db, "surveys"), bots * ((protocol.preference_form.empty() ? 0 : 1) +
                                              (protocol.post_survey.empty() ? 0 : 1)));
  EXPECT_GE(CountRows(db, "quiz_attempts"), bots);
  // Balanced block orders: consecutive counterbalancing slots.
  auto connection = store::Database::Open(db).value();
  auto slots =
      connection->Prepare("SELECT COUNT(DISTINCT counterbalance_slot) FROM participants").value();
  slots.Step().value();
  EXPECT_EQ(slots.ColumnInt(0), bots);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Shipped, ShippedProtocolTest,
                         ::testing::Values("demo_driver", "fetch_experiment1", "fetch_experiment2",
                                           "fetch_pilot"));

TEST_F(StudyApiTest, LearningMovesThePosteriorTowardsTheBotsPreferences) {
  Start();
  const int bots = 6;
  bot::BotOptions options{server_->url(), protocol_.study_id, bots, 2, 11};
  options.sigma = 0.05;
  const bot::BotReport report = bot::RunBots(options, SetFor(protocol_));
  ASSERT_EQ(report.completed, bots) << bot::FormatReport(report);
  auto db = store::Database::Open(db_).value();
  store::ParticipantStore store(*db);
  auto learner = study::StudyLearner::Create(protocol_, SetFor(protocol_)).value();
  double prior = 0, learned = 0;
  int n = 0;
  for (const auto& run : report.runs) {
    const auto participant = *store.FindParticipantByTokenHash(study::Sha256Hex(run.token)).value();
    const auto order = store.LoadBlockOrder(participant.id).value();
    for (int position = 0; position < static_cast<int>(order.size()); ++position) {
      if (protocol_.blocks[order[position]].role != study::BlockRole::kLearning) continue;
      // The prior the block started from, and the posterior mean stored after its last answer.
      const auto start =
          learner
              ->Replay(study::BlockIndex(order[position]),
                       study::SeedPath{participant.seed, study::BlockPosition(position)}, {})
              .value();
      auto last = db->Query(
                        "SELECT posterior_mean_w_json FROM answers a JOIN queries q ON "
                        "q.step_id = a.step_id JOIN steps s ON s.id = a.step_id WHERE "
                        "s.participant_id = ? AND q.block_position = ? ORDER BY q.query_index "
                        "DESC LIMIT 1",
                        participant.id, position)
                      .value();
      ASSERT_TRUE(last.Step().value());
      const auto mean = json::parse(last.ColumnText(0)).get<std::vector<double>>();
      prior += learner::Alignment(start.MeanW(), run.w_true);
      learned += learner::Alignment(Eigen::Map<const learner::Vector>(mean.data(), mean.size()),
                                    run.w_true);
      ++n;
    }
  }
  prior /= n, learned /= n;
  EXPECT_GT(learned, prior + 0.3) << "prior " << prior << ", learned " << learned;
  EXPECT_GT(learned, 0.4);  // 5 queries in d = 10: the paper's simulations reach about 0.6
}

TEST_F(StudyApiTest, InvalidSubmissionsAreRejectedAndStoreNothing) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  // At the quiz: a wrong shape.
  json quiz = AdvanceUntil(api, token, [](const json& s) { return s["kind"] == "quiz"; });
  ASSERT_EQ(quiz["kind"], "quiz");
  auto before = AllCounts();
  for (const json& bad :
       {json{{"response", {{"answers", {{"slider_direction", 2}}}}}},
        json{{"response", {{"attempt", 1}, {"answers", {{"nope", 0}}}}}},
        json{{"response", {{"attempt", 1}, {"answers", {{"slider_direction", 7}}}}}},
        json{{"response", {{"attempt", 1}, {"answers", json::array()}}}}}) {
    Reply r = Answer(api, token, quiz, bad);
    EXPECT_EQ(r.status, 422) << bad;
    EXPECT_TRUE(r.body["error"].contains("field")) << r.body;
  }
  EXPECT_EQ(AllCounts(), before);

  // At the first scale query.
  json scale = AdvanceUntil(api, token, [](const json& s) { return IsQuery(s, "scale"); });
  ASSERT_TRUE(IsQuery(scale, "scale")) << scale;
  before = AllCounts();
  const std::vector<std::pair<json, std::string>> must_fail = {
      {{{"response", {{"value", 0.05}}}}, "response.value"},   // off the 0.1 grid
      {{{"response", {{"value", 1.1}}}}, "response.value"},    // outside [-1, 1]
      {{{"response", {{"value", "0.5"}}}}, "response.value"},  // mistyped
      {{{"response", json::object()}}, "response.value"},      // missing
      {{{"meta", {{"rt_ms", 5}}}}, "response"},                // no response
      {{{"response", {{"value", 0.5}}}, {"meta", {{"rt_ms", "fast"}}}}, "meta.rt_ms"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"moved", 1}}}}, "meta.moved"},
      // Numbers outside their documented ranges (docs/api.md), before any conversion.
      {{{"response", {{"value", 0.5}}}, {"meta", {{"rt_ms", 1e300}}}}, "meta.rt_ms"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"rt_ms", -1}}}}, "meta.rt_ms"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"replays", 1e300}}}}, "meta.replays"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"syncs", 1000001}}}}, "meta.syncs"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"blurs", 2.5}}}}, "meta.blurs"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"slider_start", 1e300}}}}, "meta.slider_start"},
      {{{"response", {{"value", 0.5}}}, {"meta", {{"ended_a", "yes"}}}}, "meta.ended_a"},
      {{{"response", {{"value", 1e300}}}}, "response.value"},
      {{{"response", {{"value", 0.5}}}, {"extra", 1}}, "extra"},
  };
  for (const auto& [body, field] : must_fail) {
    Reply r = Answer(api, token, scale, body);
    EXPECT_EQ(r.status, 422) << body;
    EXPECT_EQ(r.body["error"]["field"], field) << r.body;
    EXPECT_FALSE(r.body["error"]["message"].get<std::string>().empty());
  }
  httplib::Client raw(server_->url());
  const std::string path =
      "/api/participants/" + token + "/steps/" + scale["id"].get<std::string>();
  auto not_json = raw.Post(path, "{\"response\": ", "application/json");
  EXPECT_EQ(not_json->status, 400);
  EXPECT_TRUE(json::parse(not_json->body).contains("error"));
  auto too_large = raw.Post(path, std::string(200 * 1024, ' '), "application/json");
  EXPECT_EQ(too_large->status, 413);
  EXPECT_EQ(Step(api, token)["id"], scale["id"]);  // still at the same query
  EXPECT_EQ(AllCounts(), before);

  // At the first soft-choice query: only -1, 0, 1.
  json soft = AdvanceUntil(api, token, [](const json& s) { return IsQuery(s, "soft_choice"); });
  ASSERT_TRUE(IsQuery(soft, "soft_choice")) << soft;
  before = AllCounts();
  for (double v : {0.5, -0.1, 2.0}) {
    Reply r = Answer(api, token, soft, {{"response", {{"value", v}}}});
    EXPECT_EQ(r.status, 422) << v;
    EXPECT_EQ(r.body["error"]["field"], "response.value");
  }
  EXPECT_EQ(AllCounts(), before);
  EXPECT_EQ(Answer(api, token, soft, {{"response", {{"value", -1}}}}).status, 200);
}

TEST_F(StudyApiTest, ResubmissionIsIdempotentAndStaleStepsConflict) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  json query = AdvanceUntil(api, token, [](const json& s) { return IsQuery(s, "scale", 1); });
  const json body = ValidAnswer(protocol_, query, 0.3);
  Reply first = Answer(api, token, query, body);
  ASSERT_EQ(first.status, 200) << first.body;
  const auto after_first = AllCounts();
  Reply again = Answer(api, token, query, body);
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(again.body["next"], first.body["next"]);
  EXPECT_EQ(AllCounts(), after_first);
  // The same step with another answer: 409 with the current step.
  Reply changed = Answer(api, token, query, ValidAnswer(protocol_, query, -0.3));
  EXPECT_EQ(changed.status, 409);
  EXPECT_EQ(changed.body["current"]["id"], first.body["next"]["id"]);
  EXPECT_EQ(AllCounts(), after_first);
  // A step id that is not this participant's: 404.
  EXPECT_EQ(api.Post("/api/participants/" + token + "/steps/nosuchstep", body).status, 404);
  // A stored posterior summary and score with the answer.
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare(
                   "SELECT posterior_mean_w_json, posterior_mean_alpha, query_score, rt_ms, "
                   "moved FROM answers ORDER BY step_id DESC LIMIT 1")
                 .value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(json::parse(row.ColumnText(0)).size(),
            static_cast<size_t>(SetFor(protocol_).dimension()));
  EXPECT_GT(row.ColumnDouble(1), 0.0);
  EXPECT_GT(row.ColumnDouble(2), 0.0);  // information gain in bits
  EXPECT_EQ(row.ColumnInt(3), 1234);
  EXPECT_EQ(row.ColumnInt(4), 1);
}

TEST_F(StudyApiTest, QuizRepeatsUntilCorrectAndStoresEveryAttempt) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  json quiz = AdvanceUntil(api, token, [](const json& s) { return s["kind"] == "quiz"; });
  const json wrong = {{"response", {{"attempt", 1}, {"answers", {{"slider_direction", 0}}}}}};
  Reply r = Answer(api, token, quiz, wrong);
  ASSERT_EQ(r.status, 200);
  EXPECT_FALSE(r.body["correct"].get<bool>());
  EXPECT_EQ(r.body["next"]["id"], quiz["id"]);
  EXPECT_EQ(r.body["next"]["quiz"]["attempts"], 1);
  EXPECT_EQ(r.body["next"]["quiz"]["incorrect"], json::array({"slider_direction"}));
  EXPECT_FALSE(r.body["next"]["quiz"]["questions"][0].contains("correct"));
  EXPECT_EQ(Answer(api, token, quiz, wrong).status, 200);  // a retry of the same attempt
  EXPECT_EQ(CountRows(db_, "quiz_attempts"), 1);
  EXPECT_EQ(Answer(api, token, quiz, wrong).body["next"]["quiz"]["attempts"], 1);
  // Skipping an attempt number is a conflict.
  EXPECT_EQ(Answer(api, token, quiz,
                   {{"response", {{"attempt", 3}, {"answers", {{"slider_direction", 2}}}}}})
                .status,
            409);
  Reply right = Answer(api, token, quiz,
                       {{"response", {{"attempt", 2}, {"answers", {{"slider_direction", 2}}}}}});
  EXPECT_EQ(right.status, 200);
  EXPECT_TRUE(right.body["correct"].get<bool>());
  EXPECT_NE(right.body["next"]["kind"], "quiz");
  EXPECT_EQ(CountRows(db_, "quiz_attempts"), 2);
}

TEST_F(StudyApiTest, RestartMidBlockResumesWithTheSamePosterior) {
  std::string token;
  json at_query;
  {
    Start();
    Api api(server_->url());
    token = NewParticipant(api);
    at_query = AdvanceUntil(api, token, [](const json& s) { return IsQuery(s, "scale", 2); });
    ASSERT_TRUE(IsQuery(at_query, "scale", 2));
    server_.reset();
  }
  // A copy of the database as it was, to replay the same answer on a second server.
  const std::string copy = dir_ + "/copy.sqlite3";
  std::filesystem::copy_file(db_, copy);
  if (std::filesystem::exists(db_ + "-wal"))
    std::filesystem::copy_file(db_ + "-wal", copy + "-wal");

  json next_original, next_replayed;
  {
    Start();  // the same database after a restart
    Api api(server_->url());
    EXPECT_EQ(Step(api, token), at_query);  // exactly where the participant was
    Reply r = Answer(api, token, at_query, ValidAnswer(protocol_, at_query, 0.7));
    ASSERT_EQ(r.status, 200);
    next_original = r.body["next"];
    server_.reset();
  }
  {
    TestServer other(protocol_, copy, dir_);
    Api api(other.url());
    Reply r = Answer(api, token, at_query, ValidAnswer(protocol_, at_query, 0.7));
    ASSERT_EQ(r.status, 200);
    next_replayed = r.body["next"];
  }
  // The posterior was rebuilt from the stored answers: the same next query.
  ASSERT_EQ(next_original["kind"], "query");
  EXPECT_EQ(next_original["query"]["a"], next_replayed["query"]["a"]);
  EXPECT_EQ(next_original["query"]["b"], next_replayed["query"]["b"]);
  auto a = store::Database::Open(db_).value(), b = store::Database::Open(copy).value();
  const std::string sql =
      "SELECT posterior_mean_w_json, posterior_mean_alpha FROM answers "
      "ORDER BY step_id DESC LIMIT 1";
  auto ra = a->Prepare(sql).value(), rb = b->Prepare(sql).value();
  ASSERT_TRUE(ra.Step().value() && rb.Step().value());
  EXPECT_EQ(ra.ColumnText(0), rb.ColumnText(0));
  EXPECT_EQ(ra.ColumnDouble(1), rb.ColumnDouble(1));
}

TEST_F(StudyApiTest, TokensReachOnlyTheirOwnParticipant) {
  Start();
  Api api(server_->url());
  const std::string alice = NewParticipant(api), bob = NewParticipant(api);
  EXPECT_NE(alice, bob);
  EXPECT_TRUE(study::LooksLikeToken(alice));
  const json alice_step = Step(api, alice), bob_step = Step(api, bob);
  EXPECT_NE(alice_step["id"], bob_step["id"]);
  // Alice's token with Bob's step: not found, and Bob's step is unanswered afterwards.
  EXPECT_EQ(Answer(api, alice, bob_step, ValidAnswer(protocol_, bob_step)).status, 404);
  EXPECT_EQ(Step(api, bob)["id"], bob_step["id"]);
  EXPECT_EQ(CountRows(db_, "steps"), 2);
  // Unknown, malformed and foreign-looking tokens.
  EXPECT_EQ(api.Get("/api/participants/" + std::string(32, 'A') + "/step").status, 404);
  EXPECT_EQ(api.Get("/api/participants/short/step").status, 404);
  // Alice's token with its last character changed (to one it is not).
  const std::string altered = alice.substr(0, 31) + (alice.back() == 'B' ? "C" : "B");
  EXPECT_EQ(api.Get("/api/participants/" + altered + "/step").status, 404);
}

TEST_F(StudyApiTest, ParticipantCreationResumesByProlificIdAndHonoursCapAndClosing) {
  protocol_.store_recruitment_ids = true;
  protocol_.participant_cap = 2;
  Start();
  Api api(server_->url());
  const std::string path = "/api/studies/" + protocol_.study_id + "/participants";
  Reply first =
      api.Post(path, json{{"prolific_pid", "5f1a"}, {"study_id", "S"}, {"session_id", "X"}});
  ASSERT_EQ(first.status, 201);
  EXPECT_EQ(first.body["url"], "/p/" + first.body["token"].get<std::string>());
  Reply again = api.Post(path, json{{"prolific_pid", "5f1a"}});
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(again.body["token"], first.body["token"]);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  EXPECT_EQ(api.Post(path, json{{"prolific_pid", "other"}}).status, 201);
  Reply full = api.Post(path, json::object());
  EXPECT_EQ(full.status, 409);
  EXPECT_FALSE(full.body["error"]["message"].get<std::string>().empty());
  EXPECT_EQ(api.Post(path, json{{"prolific_pid", "5f1a"}}).status, 200);  // resuming still works
  EXPECT_EQ(api.Post(path, json{{"label", 5}}).status, 422);
  EXPECT_EQ(api.Post(path, json{{"unknown", "x"}}).body["error"]["field"], "unknown");
  EXPECT_EQ(api.Post("/api/studies/nosuchstudy/participants", json::object()).status, 404);
  {
    auto db = store::Database::Open(db_).value();
    ASSERT_TRUE(store::AdminStore(*db).SetOpen(protocol_.study_id, false).ok());
  }
  EXPECT_EQ(api.Post(path, json::object()).status, 403);
  EXPECT_EQ(api.Get("/api/studies/" + protocol_.study_id).body["open"], false);
}

TEST_F(StudyApiTest, RecruitmentIdsAreStoredOnlyIfTheProtocolSaysSo) {
  ASSERT_FALSE(protocol_.store_recruitment_ids);  // the demo does not
  Start();
  Api api(server_->url());
  NewParticipant(api, json{{"prolific_pid", "5f1a"}, {"mturk_worker_id", "W"}});
  NewParticipant(api, json{{"prolific_pid", "5f1a"}});  // no resume without stored ids
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare(
                   "SELECT COUNT(*) FROM participants WHERE prolific_pid IS NULL AND "
                   "mturk_worker_id IS NULL AND user_agent IS NULL")
                 .value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnInt(0), 2);
}

// Every row of a participant, table by table (by their steps or their id).
std::map<std::string, std::int64_t> RowsOf(const std::string& db_path, std::int64_t participant) {
  auto db = store::Database::Open(db_path).value();
  std::map<std::string, std::int64_t> rows;
  const std::string by_step = " WHERE step_id IN (SELECT id FROM steps WHERE participant_id = ?)";
  for (const auto& [table, where] : std::vector<std::pair<std::string, std::string>>{
           {"participants", " WHERE id = ?"},
           {"block_assignments", " WHERE participant_id = ?"},
           {"steps", " WHERE participant_id = ?"},
           {"queries", by_step},
           {"answers", by_step},
           {"ratings", by_step},
           {"surveys", by_step},
           {"quiz_attempts", by_step},
           {"client_events", " WHERE participant_id = ?"},
           {"posterior_snapshots", " WHERE participant_id = ?"}}) {
    auto s = db->Query("SELECT COUNT(*) FROM " + table + where, participant).value();
    s.Step().value();
    rows[table] = s.ColumnInt(0);
  }
  return rows;
}

TEST_F(StudyApiTest, WithdrawalDeletesEverythingOfThatParticipantAndNothingElse) {
  protocol_.allow_withdrawal = true;
  Start();
  const int bots = 2;
  bot::BotOptions options{server_->url(), protocol_.study_id, bots, 2, 5};
  options.max_steps = 12;  // both stop mid-study, with answers, a rating and snapshots stored
  const bot::BotReport report = bot::RunBots(options, SetFor(protocol_));
  Api api(server_->url());
  const std::string leaving = report.runs[0].token, staying = report.runs[1].token;
  EXPECT_TRUE(Step(api, leaving)["withdrawal"].get<bool>());
  // The bots ran concurrently: which participant id each got is not known in advance.
  auto id_of = [&](const std::string& token) {
    auto db = store::Database::Open(db_).value();
    return store::ParticipantStore(*db)
        .FindParticipantByTokenHash(study::Sha256Hex(token))
        .value()
        ->id;
  };
  const std::int64_t leaving_id = id_of(leaving), staying_id = id_of(staying);
  const auto before_other = RowsOf(db_, staying_id);
  EXPECT_GT(RowsOf(db_, leaving_id)["answers"], 0);
  EXPECT_GT(before_other.at("posterior_snapshots"), 0);
  EXPECT_EQ(api.Post("/api/participants/" + leaving + "/withdraw", json::object()).status, 422);
  Reply gone = api.Post("/api/participants/" + leaving + "/withdraw", json{{"confirm", true}});
  ASSERT_EQ(gone.status, 200) << gone.body;
  for (const auto& [table, count] : RowsOf(db_, leaving_id)) EXPECT_EQ(count, 0) << table;
  EXPECT_EQ(RowsOf(db_, staying_id), before_other);  // the other participant is untouched
  EXPECT_EQ(api.Get("/api/participants/" + leaving + "/step").status, 404);
  EXPECT_EQ(Step(api, staying)["kind"].is_string(), true);
  // The deletion is recorded, with nothing about the person.
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT study_id, reason FROM deletions").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnText(0), protocol_.study_id);
  EXPECT_EQ(row.ColumnText(1), "withdrawn");
  EXPECT_FALSE(row.Step().value());
}

TEST_F(StudyApiTest, WithdrawalIsRefusedWhenTheProtocolDoesNotOfferIt) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  EXPECT_FALSE(Step(api, token)["withdrawal"].get<bool>());
  EXPECT_EQ(api.Post("/api/participants/" + token + "/withdraw", json{{"confirm", true}}).status,
            403);
  EXPECT_EQ(CountRows(db_, "participants"), 1);
  EXPECT_EQ(
      api.Post("/api/participants/" + std::string(32, 'A') + "/withdraw", json{{"confirm", true}})
          .status,
      404);
}

TEST_F(StudyApiTest, ChangedSecretOrBreakingProtocolIsRefusedAtStart) {
  Start();
  Api api(server_->url());
  NewParticipant(api);
  server_.reset();
  auto wrong_secret = study::StudyEngine::Create(protocol_, SetFor(protocol_),
                                                 {db_, "another secret of 32 bytes!!!!!", 1});
  ASSERT_FALSE(wrong_secret.ok());
  EXPECT_NE(wrong_secret.status().message().find("secret"), std::string::npos);
  // A change that would break the stored answers (a block removed) is refused with the reason;
  // a harmless one becomes version 2 (protocol_versions_test.cc walks that through).
  study::Protocol broken = protocol_;
  const std::string removed = broken.blocks.back().id;
  broken.blocks.pop_back();
  broken.source_text += " ";
  auto refused = study::StudyEngine::Create(broken, SetFor(protocol_),
                                            {db_, "0123456789abcdef0123456789abcdef", 1});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("block '" + removed + "'"), std::string::npos)
      << refused.status().message();
  EXPECT_NE(refused.status().message().find("new study id"), std::string::npos);
  study::Protocol changed = protocol_;
  changed.source_text += " ";
  auto accepted = study::StudyEngine::Create(changed, SetFor(protocol_),
                                             {db_, "0123456789abcdef0123456789abcdef", 1});
  ASSERT_TRUE(accepted.ok()) << accepted.status().message();
  EXPECT_EQ((*accepted)->context().protocol_version(), 2);
}

TEST_F(StudyApiTest, DecliningConsentEndsTheStudyWithoutACode) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  json consent = Step(api, token);
  ASSERT_EQ(consent["kind"], "consent");
  EXPECT_EQ(consent["consent"]["version"], protocol_.consent.version);
  Reply r = Answer(api, token, consent, {{"response", {{"consent", false}}}});
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["next"]["kind"], "complete");
  EXPECT_TRUE(r.body["next"]["complete"]["declined"].get<bool>());
  EXPECT_FALSE(r.body["next"]["complete"].contains("code"));
  auto db = store::Database::Open(db_).value();
  auto row = db->Prepare("SELECT status, consent_given, consent_version FROM participants").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnText(0), "returned");
  EXPECT_EQ(row.ColumnInt(1), 0);
  EXPECT_EQ(row.ColumnText(2), protocol_.consent.version);
}

TEST_F(StudyApiTest, MediaSupportsRangesValidatorsAndNothingElse) {
  const auto& set = SetFor(protocol_);
  const std::string id = set.ids()[3];
  std::string video(5000, '\0');
  for (size_t i = 0; i < video.size(); ++i) video[i] = static_cast<char>(i * 7 % 251);
  std::ofstream(dir_ + "/" + id + ".mp4", std::ios::binary) << video;
  std::ofstream(dir_ + "/secret.txt") << "not for participants";
  Start();
  Api api(server_->url());
  const std::string path = "/media/" + protocol_.study_id + "/" + id + ".mp4";

  auto whole = api.Raw(path);
  ASSERT_EQ(whole->status, 200);
  EXPECT_EQ(whole->body, video);
  EXPECT_EQ(whole->get_header_value("Accept-Ranges"), "bytes");
  EXPECT_EQ(whole->get_header_value("Content-Type"), "video/mp4");
  EXPECT_FALSE(whole->get_header_value("Cache-Control").empty());
  EXPECT_FALSE(whole->get_header_value("Last-Modified").empty());
  const std::string etag = whole->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());

  auto two = api.Raw(path, {{"Range", "bytes=0-1"}});
  EXPECT_EQ(two->status, 206);
  EXPECT_EQ(two->body, video.substr(0, 2));
  EXPECT_EQ(two->get_header_value("Content-Range"), "bytes 0-1/5000");
  auto suffix = api.Raw(path, {{"Range", "bytes=-100"}});
  EXPECT_EQ(suffix->status, 206);
  EXPECT_EQ(suffix->body, video.substr(4900));
  EXPECT_EQ(suffix->get_header_value("Content-Range"), "bytes 4900-4999/5000");
  auto open_end = api.Raw(path, {{"Range", "bytes=4990-"}});
  EXPECT_EQ(open_end->status, 206);
  EXPECT_EQ(open_end->body, video.substr(4990));
  auto past_end = api.Raw(path, {{"Range", "bytes=5000-"}});
  EXPECT_EQ(past_end->status, 416);
  EXPECT_EQ(past_end->get_header_value("Content-Range"), "bytes */5000");
  auto cached = api.Raw(path, {{"If-None-Match", etag}});
  EXPECT_EQ(cached->status, 304);
  EXPECT_TRUE(cached->body.empty());

  // Only the set's <id>.mp4 / <id>.jpg: no other file, no traversal, no other study.
  for (const std::string& bad :
       {"/media/" + protocol_.study_id + "/secret.txt",
        "/media/" + protocol_.study_id + "/secret.mp4",
        "/media/" + protocol_.study_id + "/..%2Fstudy.sqlite3.mp4",
        "/media/" + protocol_.study_id + "/%2E%2E/" + id + ".mp4", "/media/other/" + id + ".mp4",
        "/media/" + protocol_.study_id + "/" + set.ids()[4] + ".mp4"}) {
    auto r = api.Raw(bad);
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 404) << bad;
  }
  EXPECT_EQ(api.Get("/healthz").body["status"], "ok");
  EXPECT_EQ(api.Get("/api/nothing").status, 404);
}

TEST_F(StudyApiTest, StepsCarryWhatThePageNeeds) {
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  json step = AdvanceUntil(api, token, [](const json& s) { return IsQuery(s, "scale"); });
  EXPECT_GE(step["index"].get<int>(), 3);  // after consent, instructions and the quiz
  EXPECT_EQ(step["total"], static_cast<int>(study::PlanSteps(protocol_, {0, 1, 2}).size()));
  const json& q = step["query"];
  EXPECT_EQ(q["feedback"]["epsilon"], 0.1);
  EXPECT_EQ(q["feedback"]["labels"]["a"], "Strongly prefer A");
  EXPECT_EQ(q["count"], 5);
  for (const char* side : {"a", "b"}) {
    EXPECT_EQ(q[side]["video"], "/media/demo_driver/" + q[side]["id"].get<std::string>() + ".mp4");
    EXPECT_EQ(q[side]["poster"], "/media/demo_driver/" + q[side]["id"].get<std::string>() + ".jpg");
  }
  EXPECT_NE(q["a"]["id"], q["b"]["id"]);
  json rating = AdvanceUntil(api, token, [](const json& s) { return s["kind"] == "rating"; });
  ASSERT_EQ(rating["kind"], "rating");
  EXPECT_EQ(rating["rating"]["statement"], protocol_.rating.statement);
  EXPECT_EQ(rating["rating"]["labels"].size(), 5u);
  EXPECT_TRUE(rating["rating"]["trajectory"]["video"].is_string());
  json done = AdvanceUntil(api, token, [](const json&) { return false; });
  EXPECT_EQ(done["complete"]["code"], protocol_.completion.code);
  EXPECT_EQ(Answer(api, token, done, {{"response", json::object()}}).status, 409);
}

// What the page shows beyond the answer controls: the study's title on every step, the
// explanation of a wrong quiz answer with the instructions to read again, the rating's
// explanation, and whether each block's videos must be watched to the end.
TEST_F(StudyApiTest, StepsCarryTheirExplanationsAndTheBlocksWatchRule) {
  protocol_.require_videos_watched = true;      // the study's default...
  protocol_.blocks[1].require_watched = false;  // ...which a block may override
  protocol_.quiz[0].explanation = "Towards the one you prefer.";
  Start();
  Api api(server_->url());
  const std::string token = NewParticipant(api);
  json step = AdvanceUntil(api, token, [](const json& s) { return s["kind"] == "quiz"; });
  EXPECT_EQ(step["study"]["title"], protocol_.title);
  EXPECT_EQ(step["quiz"]["explanations"], json::object()) << "nothing explained before an answer";
  json wrong = ValidAnswer(protocol_, step);
  wrong["response"]["answers"][protocol_.quiz[0].id] = (protocol_.quiz[0].correct + 1) % 3;
  Reply r = Answer(api, token, step, wrong);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.body["correct"], false);
  EXPECT_EQ(r.body["next"]["quiz"]["explanations"][protocol_.quiz[0].id],
            "Towards the one you prefer.");
  EXPECT_EQ(r.body["next"]["quiz"]["instructions"], protocol_.instructions);
  std::map<std::string, bool> watched;  // block id -> require_watched of its first query
  step = r.body["next"];
  while (step["kind"] != "complete") {
    if (step["kind"] == "query") {
      watched.emplace(step["query"]["block"]["id"], step["query"]["require_watched"]);
    }
    if (step["kind"] == "rating") {
      EXPECT_EQ(step["rating"]["explanation"], protocol_.rating.explanation);
    }
    r = Answer(api, token, step, ValidAnswer(protocol_, step));
    ASSERT_EQ(r.status, 200) << r.body;
    step = r.body["next"];
  }
  EXPECT_EQ(watched, (std::map<std::string, bool>{{protocol_.blocks[0].id, true},
                                                  {protocol_.blocks[1].id, false},
                                                  {protocol_.blocks[2].id, true}}));
}

}  // namespace
}  // namespace scalestudy::testing
