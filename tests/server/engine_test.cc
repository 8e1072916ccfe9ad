// The study engine called directly (no HTTP): the generic flow of every step kind, and the codes
// of its errors. The HTTP tests (api_test.cc) check the same behaviour on the wire.
#include <gtest/gtest.h>

#include <map>

#include "engine_harness.h"
#include "store/stores.h"
#include "store/study_results.h"
#include "study/current_step_detail.h"
#include "study/step_plan.h"
#include "study/steps/step_type.h"
#include "study/token.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;
using study::ParticipantStatus;

class EngineTest : public ::testing::Test {
 protected:
  EngineHarness harness_{WithoutAnswerFloor(WithLightSampler(ShippedProtocol("demo_driver")))};
  study::StudyEngine& engine() { return harness_.engine(); }

  json Current(const std::string& token) { return engine().CurrentStep(token).value(); }
  base::StatusOr<study::SubmitReply> Answer(const std::string& token, const json& step,
                                            const json& body) {
    return engine().SubmitStep(token, step["id"].get<std::string>(), body);
  }
};

TEST_F(EngineTest, PlaysEveryStepOfThePlanAndCompletes) {
  const std::string token = harness_.Register();
  std::vector<std::string> kinds;
  json step = Current(token);
  for (int guard = 0; step["kind"] != "complete" && guard < 100; ++guard) {
    kinds.push_back(step["kind"]);
    auto reply = Answer(token, step, harness_.AnswerFor(step, 0.5));
    ASSERT_TRUE(reply.ok()) << step["kind"] << ": " << reply.status().message();
    if (step["kind"] == "quiz") {
      EXPECT_EQ(reply->fields["correct"], true);
    }
    step = reply->next;
  }
  EXPECT_EQ(step["kind"], "complete");
  EXPECT_EQ(step["complete"]["declined"], false);

  auto db = store::Database::Open(harness_.database_path()).value();
  store::ParticipantStore store(*db);
  const auto participant = store.FindParticipantByTokenHash(study::Sha256Hex(token)).value();
  ASSERT_TRUE(participant.has_value());
  EXPECT_EQ(participant->status, ParticipantStatus::kCompleted);
  std::vector<std::string> planned;
  for (const auto& s :
       study::PlanSteps(harness_.protocol(), store.LoadBlockOrder(participant->id).value()))
    if (s.kind != study::StepKind("complete"))  // as shown: attention checks are queries
      planned.emplace_back(study::ToString(study::StepTypeFor(s.kind).shown_as()));
  EXPECT_EQ(kinds, planned);
  EXPECT_EQ(engine().Progress().value().completed, 1);
}

// steps.kind holds any plain word (no SQL lists the kinds): a stored step of a kind that no step
// type declares (a database written by another build) is refused by name when its participant's
// session is read, and nothing is changed.
TEST_F(EngineTest, AStoredStepOfAnUnregisteredKindIsRefusedByName) {
  const std::string token = harness_.Register();
  const json consent = Current(token);
  ASSERT_TRUE(Answer(token, consent, harness_.AnswerFor(consent)).ok());
  {
    auto db = store::Database::Open(harness_.database_path()).value();
    ASSERT_TRUE(db->Run("UPDATE steps SET kind = 'video' WHERE step_index = 0").ok());
  }
  std::vector<std::string> log;
  harness_.Restart([&log](const std::string& line) { log.push_back(line); });
  const auto step = engine().CurrentStep(token);
  ASSERT_FALSE(step.ok());
  EXPECT_EQ(step.status().code(), base::StatusCode::kInternal);  // the page's words; logged:
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("step 0 is of kind 'video', which no step type declares"),
            std::string::npos)
      << log[0];
  auto db = store::Database::Open(harness_.database_path()).value();
  store::ParticipantStore store(*db);
  const auto participant = store.FindParticipantByTokenHash(study::Sha256Hex(token)).value();
  ASSERT_TRUE(participant.has_value());
  const auto steps = store.LoadSteps(participant->id).value();
  ASSERT_EQ(steps.size(), 2u);  // the answered consent and the step shown after it
  EXPECT_EQ(study::ToString(steps[0].kind), "video");
  EXPECT_TRUE(steps[0].response_json.has_value());
  harness_.Restart();  // no engine logs to `log` past its scope
}

TEST_F(EngineTest, UnknownLinksAndStepsAreNotFoundWithTheirField) {
  const auto unknown = engine().CurrentStep("AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), base::StatusCode::kNotFound);
  EXPECT_EQ(unknown.status().field(), "token");
  EXPECT_EQ(engine().CurrentStep("not a token").status().field(), "token");

  const std::string token = harness_.Register();
  const auto step = engine().SubmitStep(token, "nosuchstep", json::object());
  EXPECT_EQ(step.status().code(), base::StatusCode::kNotFound);
  EXPECT_EQ(step.status().field(), "step_id");
}

TEST_F(EngineTest, ABadResponseIsAnInvalidArgumentNamingTheField) {
  const std::string token = harness_.Register();
  const json consent = Current(token);
  for (const json& body : {json::array(), json("text"), json{{"response", {{"consent", 1}}}},
                           json{{"response", {{"consent", true}}}, {"extra", 1}}}) {
    const auto reply = Answer(token, consent, body);
    ASSERT_FALSE(reply.ok()) << body;
    EXPECT_EQ(reply.status().code(), base::StatusCode::kInvalidArgument) << body;
    EXPECT_FALSE(reply.status().message().empty());
  }
  EXPECT_EQ(Answer(token, consent, {{"response", {{"consent", 1}}}}).status().field(),
            "response.consent");
  EXPECT_EQ(Current(token)["id"], consent["id"]);  // nothing was stored
}

TEST_F(EngineTest, ARetryGetsTheSameReplyAndAnotherAnswerAConflictWithTheCurrentStep) {
  const std::string token = harness_.Register();
  const json consent = Current(token);
  const json body = harness_.AnswerFor(consent);
  const auto first = Answer(token, consent, body);
  ASSERT_TRUE(first.ok());
  const auto again = Answer(token, consent, body);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->next["id"], first->next["id"]);

  const auto changed = Answer(token, consent, {{"response", {{"consent", false}}}});
  ASSERT_FALSE(changed.ok());
  EXPECT_EQ(changed.status().code(), base::StatusCode::kConflict);
  const base::Status conflict = changed.status();
  const auto* detail = conflict.detail<study::CurrentStepDetail>();
  ASSERT_NE(detail, nullptr);
  EXPECT_EQ(detail->current["id"], first->next["id"]);
}

TEST_F(EngineTest, AWrongQuizAttemptStaysAndTheWrongQuestionsAreNamed) {
  const std::string token = harness_.Register();
  json step = Current(token);
  while (step["kind"] != "quiz") step = Answer(token, step, harness_.AnswerFor(step))->next;
  json wrong = harness_.AnswerFor(step);
  const std::string first_question = harness_.protocol().quiz.front().id;
  wrong["response"]["answers"][first_question] = (harness_.protocol().quiz.front().correct + 1) % 2;
  const auto reply = Answer(token, step, wrong);
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->fields["correct"], false);
  EXPECT_EQ(reply->next["id"], step["id"]);
  EXPECT_EQ(reply->next["quiz"]["attempts"], 1);
  EXPECT_EQ(reply->next["quiz"]["incorrect"], json::array({first_question}));
  const auto skipped = Answer(token, step, [&] {
    json b = harness_.AnswerFor(reply->next);
    b["response"]["attempt"] = 5;
    return b;
  }());
  EXPECT_EQ(skipped.status().code(), base::StatusCode::kConflict);
  EXPECT_EQ(skipped.status().field(), "response.attempt");
}

TEST_F(EngineTest, DeclinedConsentEndsTheStudyAsReturned) {
  const std::string token = harness_.Register();
  const auto reply = Answer(token, Current(token), {{"response", {{"consent", false}}}});
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->next["kind"], "complete");
  EXPECT_EQ(reply->next["complete"]["declined"], true);
  EXPECT_FALSE(reply->next["complete"].contains("code"));
  const auto done = Answer(token, reply->next, json::object());
  EXPECT_EQ(done.status().code(), base::StatusCode::kConflict);
}

TEST_F(EngineTest, AClosedStudyRefusesNewParticipantsButResumesKnownOnes) {
  const json retry_key = {{"client_request_id", "registration-0000001"}};
  const auto first = engine().CreateParticipant(retry_key, "");
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(first->resumed);
  ASSERT_TRUE(engine().SetStudyOpen(false).ok());
  const auto refused = engine().CreateParticipant(json::object(), "");
  EXPECT_EQ(refused.status().code(), base::StatusCode::kPermissionDenied);
  EXPECT_EQ(refused.status().field(), "study");
  const auto resumed = engine().CreateParticipant(retry_key, "");  // its reply was lost
  ASSERT_TRUE(resumed.ok());
  EXPECT_TRUE(resumed->resumed);
  EXPECT_EQ(resumed->token, first->token);
  EXPECT_EQ(engine().CreateParticipant({{"label", 3}}, "").status().field(), "label");
  // A control character would be raw in the export's CSV files (a NUL makes them binary).
  for (const std::string& label : {std::string("a\0b", 3), std::string("a\x1b[2Jb")})
    EXPECT_EQ(engine().CreateParticipant({{"label", label}}, "").status().field(), "label");
  EXPECT_FALSE(engine().Info().value().open);
}

TEST_F(EngineTest, WithdrawalNeedsConfirmationAndTheProtocolsPermission) {
  const std::string token = harness_.Register();
  EXPECT_EQ(engine().Withdraw(token, json::object()).status().field(), "confirm");
  EXPECT_EQ(engine().Withdraw(token, {{"confirm", 1}}).status().code(),
            base::StatusCode::kInvalidArgument);
  EXPECT_EQ(engine().Withdraw(token, {{"confirm", true}}).status().code(),
            base::StatusCode::kPermissionDenied);  // demo_driver does not offer it
}

TEST_F(EngineTest, AdminDeletionOfAnUnknownParticipantIsNotFound) {
  const base::Status missing = engine().DeleteParticipant(12345);
  EXPECT_EQ(missing.code(), base::StatusCode::kNotFound);
  EXPECT_EQ(missing.field(), "participant");
  const std::string token = harness_.Register();
  const auto id = engine().CreateParticipant(json::object(), "").value().participant;
  EXPECT_TRUE(engine().DeleteParticipant(id).ok());
  EXPECT_TRUE(engine().CurrentStep(token).ok());  // only that participant
}

// A question whose successor does not depend on its answer names the successor's videos for the
// page to load ahead: a random learning block's queries do; an information-gain block's do not.
TEST(PrefetchTest, ARandomBlockPrefetchesItsNextQueryAndAnAdaptiveBlockDoesNot) {
  study::Protocol protocol = WithoutAnswerFloor(WithLightSampler(ShippedProtocol("demo_driver")));
  ASSERT_EQ(protocol.blocks[0].algorithm, study::Algorithm::kInformationGain);
  protocol.blocks[0].algorithm = study::Algorithm::kRandom;
  const std::string random_block = protocol.blocks[0].id, adaptive_block = protocol.blocks[1].id;
  ASSERT_EQ(protocol.blocks[1].algorithm, study::Algorithm::kInformationGain);
  ASSERT_TRUE(protocol.blocks[0].attention_checks.empty() &&
              protocol.blocks[1].attention_checks.empty());
  EngineHarness harness(protocol, "prefetch");
  const std::string token = harness.Register();
  std::map<std::string, std::vector<json>> shown;  // block id -> its questions' steps
  json step = harness.engine().CurrentStep(token).value();
  while (step["kind"] != "complete") {
    if (step["kind"] == "query") shown[step["query"]["block"]["id"]].push_back(step);
    auto reply = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                             harness.AnswerFor(step, 0.3));
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    step = reply->next;
  }
  const std::vector<json>& random = shown[random_block];
  ASSERT_EQ(random.size(), static_cast<size_t>(protocol.blocks[0].queries));
  for (size_t i = 0; i + 1 < random.size(); ++i) {
    const json& next = random[i + 1]["query"];
    EXPECT_EQ(random[i]["prefetch"], json({next["a"]["video"], next["b"]["video"]})) << i;
  }
  EXPECT_FALSE(random.back().contains("prefetch"));  // the block's last question
  ASSERT_FALSE(shown[adaptive_block].empty());
  for (const json& query : shown[adaptive_block]) EXPECT_FALSE(query.contains("prefetch"));
}

// The demo's validation block has an attention check (identical trajectories, "equal") after
// its third query: shown as a query, stored with pass or fail, never an answer.
TEST_F(EngineTest, AnAttentionCheckLooksLikeAQueryAndIsStoredWithItsOutcome) {
  const study::AttentionCheck& check = harness_.protocol().blocks[2].attention_checks.at(0);
  for (const double value : {0.1, 0.6}) {  // within the tolerance of "equal", then not
    const std::string token = harness_.Register();
    json step = Current(token);
    std::vector<json> validation;  // the validation block's questions as shown
    while (step["kind"] != "complete") {
      if (step["kind"] == "query" && step["query"]["block"]["id"] == "validation")
        validation.push_back(step);
      auto reply = Answer(token, step, harness_.AnswerFor(step, value));
      ASSERT_TRUE(reply.ok()) << step["kind"] << ": " << reply.status().message();
      step = reply->next;
    }
    ASSERT_EQ(validation.size(), 6u);
    const json& shown = validation[3];
    EXPECT_EQ(shown["query"]["a"]["id"], check.a);
    EXPECT_EQ(shown["query"]["b"]["id"], check.b);
    for (int i = 0; i < 6; ++i) {  // numbered among the block's questions like the queries
      EXPECT_EQ(validation[i]["query"]["index"], i);
      EXPECT_EQ(validation[i]["query"]["count"], 6);
      // No tell-tale field: each but the last prefetches the next question's videos.
      EXPECT_EQ(validation[i].contains("prefetch"), i < 5) << i;
      if (i < 5) {
        EXPECT_EQ(validation[i]["prefetch"][0], validation[i + 1]["query"]["a"]["video"]) << i;
      }
    }
  }
  auto db = store::Database::Open(harness_.database_path()).value();
  auto column = [&](const std::string& sql) {
    std::vector<std::string> out;
    auto s = db->Prepare(sql).value();
    while (s.Step().value()) out.push_back(s.ColumnText(0));
    return out;
  };
  EXPECT_EQ(column("SELECT passed || ' ' || expect || ' ' || value FROM attention_checks "
                   "ORDER BY step_id"),
            (std::vector<std::string>{"1 equal 0.1", "0 equal 0.6"}));
  EXPECT_EQ(column("SELECT kind FROM steps WHERE id IN (SELECT step_id FROM "
                   "attention_checks)"),
            (std::vector<std::string>{"attention_check", "attention_check"}));
  EXPECT_EQ(column("SELECT COUNT(*) FROM answers"), std::vector<std::string>{"30"});  // 2 x 15
  const auto tables = engine().ExportTables().value();
  for (const auto& table : tables) {
    if (table.name == "attention_checks") {
      EXPECT_EQ(table.rows.size(), 2u);
    }
    if (table.name == "participants") {  // the kind's counts: the first passed, the second not
      const auto at = [&](const char* name) {
        return static_cast<size_t>(std::find(table.columns.begin(), table.columns.end(), name) -
                                   table.columns.begin());
      };
      ASSERT_LT(at("attention_checks_failed"), table.columns.size());
      ASSERT_EQ(table.rows.size(), 2u);
      using Cell = store::Cell;
      EXPECT_EQ(table.rows[0][at("attention_checks_passed")], Cell(std::int64_t{1}));
      EXPECT_EQ(table.rows[0][at("attention_checks_failed")], Cell(std::int64_t{0}));
      EXPECT_EQ(table.rows[1][at("attention_checks_passed")], Cell(std::int64_t{0}));
      EXPECT_EQ(table.rows[1][at("attention_checks_failed")], Cell(std::int64_t{1}));
      EXPECT_EQ(at("attention_checks_passed") + 1, at("attention_checks_failed"));
      EXPECT_EQ(at("user_agent") + 1, at("attention_checks_passed"));
    }
  }
}

// The dashboard's and the analysis' read model (store::LoadParticipantResults) is what the kinds
// file from their own tables: each rating at its block's position, each attention check with its
// outcome, and the post-survey's response but not the preference form's (one table, two kinds).
TEST(EngineResultsTest, TheKindsFileTheirRowsIntoTheParticipantsResults) {
  study::Protocol protocol = WithoutAnswerFloor(WithLightSampler(ShippedProtocol("demo_driver")));
  protocol.preference_form = protocol.post_survey;
  EngineHarness harness(protocol, "results");
  const std::string token = harness.Register();
  json step = harness.engine().CurrentStep(token).value();
  for (int guard = 0; step["kind"] != "complete" && guard < 100; ++guard) {
    // 0.6 fails the validation block's "equal" check.
    auto reply = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                             harness.AnswerFor(step, 0.6));
    ASSERT_TRUE(reply.ok()) << step["kind"] << ": " << reply.status().message();
    step = reply->next;
  }
  auto db = store::Database::Open(harness.database_path()).value();
  const auto results =
      store::LoadParticipantResults(*db, protocol.study_id, study::StoredStepKinds()).value();
  ASSERT_EQ(results.size(), 1u);
  const store::ParticipantResults& p = results[0];
  std::vector<std::pair<int, int>> ratings;  // (position, the harness's rating 3)
  int validation_at = -1;
  for (size_t at = 0; at < p.block_order.size(); ++at) {
    if (protocol.blocks[p.block_order[at]].role == study::BlockRole::kLearning)
      ratings.emplace_back(static_cast<int>(at), 3);
    else
      validation_at = static_cast<int>(at);
  }
  ASSERT_EQ(ratings.size(), 2u);
  EXPECT_EQ(p.ratings, ratings);
  ASSERT_EQ(p.attention_checks.size(), 1u);
  EXPECT_EQ(p.attention_checks[0].block_position, validation_at);
  EXPECT_EQ(p.attention_checks[0].check_index, 0);
  EXPECT_DOUBLE_EQ(p.attention_checks[0].value, 0.6);
  EXPECT_FALSE(p.attention_checks[0].passed);
  EXPECT_EQ(p.attention_checks_passed, 0);
  EXPECT_EQ(p.attention_checks_failed, 1);
  auto survey = db->Prepare("SELECT response_json FROM surveys WHERE kind = 'survey'").value();
  ASSERT_TRUE(survey.Step().value());
  EXPECT_EQ(p.post_surveys_json, std::vector<std::string>{survey.ColumnText(0)});
  EXPECT_EQ(p.answers.size(), 15u);  // the store's own rows, beside the kinds'
}

// An "equal" check's tolerance is the protocol's: 0.6 fails the default 0.2 (above) and passes
// 0.7.
TEST(EngineAttentionCheckTest, TheToleranceIsTheProtocols) {
  study::Protocol protocol = WithoutAnswerFloor(WithLightSampler(ShippedProtocol("demo_driver")));
  protocol.blocks[2].attention_checks.at(0).tolerance = 0.7;
  EngineHarness harness(protocol, "engine_tolerance");
  const std::string token = harness.Register();
  json step = harness.engine().CurrentStep(token).value();
  while (step["kind"] != "complete") {
    auto reply = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                             harness.AnswerFor(step, 0.6));
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    step = reply->next;
  }
  auto db = store::Database::Open(harness.database_path()).value();
  auto row = db->Prepare("SELECT passed, value FROM attention_checks").value();
  ASSERT_TRUE(row.Step().value());
  EXPECT_EQ(row.ColumnInt(0), 1);
  EXPECT_DOUBLE_EQ(row.ColumnDouble(1), 0.6);
}

}  // namespace
}  // namespace scalestudy::testing
