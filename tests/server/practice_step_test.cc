// The practice question (study/steps/practice_step.cc): its protocol fragment, its place in the
// plan, and a participant answering it through the engine: feedback in the protocol's words,
// its own table, never learned from.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "engine_harness.h"
#include "store/database.h"
#include "store/participant_timing.h"
#include "store/step_table.h"
#include "study/step_plan.h"
#include "study/steps/step_type.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

json Demo() {
  std::ifstream in(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/demo_driver.json");
  return json::parse(in);
}

// Bands over the whole scale: strongly (|v| >= 0.6), a little, about equal (|v| <= 0.2).
json ScaleBands() {
  return json::array({{{"min", 0.6}, {"max", 1}, {"text", "You said you strongly prefer {A}."}},
                      {{"min", 0.3}, {"max", 0.5}, {"text", "You said you prefer {A}."}},
                      {{"min", -0.2}, {"max", 0.2}, {"text", "You said they are about equal."}},
                      {{"min", -0.5}, {"max", -0.3}, {"text", "You said you prefer {B}."}},
                      {{"min", -1}, {"max", -0.6}, {"text", "You said you strongly prefer {B}."}}});
}

// The demo with a practice question before its first (scale) and second (soft choice) blocks.
json DemoWithPractice() {
  json j = Demo();
  j["blocks"][0]["practice"] = {{"title", "Practice: how the slider works"},
                                {"a", "d001"},
                                {"b", "d002"},
                                {"feedback", ScaleBands()}};
  j["blocks"][1]["practice"] = {
      {"title", "Practice: the three buttons"},
      {"a", "d003"},
      {"b", "d004"},
      {"feedback", json::array({{{"min", -1}, {"max", -1}, {"text", "You chose {B}."}},
                                {{"min", 0}, {"max", 0}, {"text", "You chose About equal."}},
                                {{"min", 1}, {"max", 1}, {"text", "You chose {A}."}}})}};
  return j;
}

study::Protocol Parsed(const json& j) {
  auto p = study::ParseProtocol(j.dump(), "practice.json",
                                std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols");
  EXPECT_TRUE(p.ok()) << p.status().message();
  return p.value();
}

// Every mistake in the fragment names its JSON path.
TEST(PracticeProtocolTest, MistakesNameTheirPath) {
  const std::vector<std::pair<std::function<void(json&)>, std::string>> cases = {
      {[](json& p) { p["colour"] = 1; }, "$.blocks[0].practice: unknown field 'colour'"},
      {[](json& p) { p.erase("title"); }, "$.blocks[0].practice: missing required field 'title'"},
      {[](json& p) { p["b"] = "d001"; }, "$.blocks[0].practice.b: must differ from 'a'"},
      {[](json& p) { p.erase("feedback"); }, "$.blocks[0].practice: missing required field"},
      {[](json& p) { p["feedback"] = json::array(); }, "$.blocks[0].practice.feedback: needs"},
      {[](json& p) { p["feedback"][0]["min"] = 1.5; }, "$.blocks[0].practice.feedback[0]: needs"},
      {[](json& p) { p["feedback"][1]["text"] = "{C}"; },
       "$.blocks[0].practice.feedback[1].text: the only placeholders"},
      // 0.3 .. 0.5 removed: 0.3, 0.4 and 0.5 have no text.
      {[](json& p) { p["feedback"].erase(1); },
       "$.blocks[0].practice.feedback: no text for the answer 0.3"},
  };
  for (const auto& [mutate, expected] : cases) {
    json j = DemoWithPractice();
    mutate(j["blocks"][0]["practice"]);
    auto p = study::ParseProtocol(j.dump(), "practice.json");
    ASSERT_FALSE(p.ok()) << expected;
    EXPECT_NE(p.status().message().find(expected), std::string::npos) << p.status().message();
  }
}

// The soft-choice block's answers are -1, 0 and 1: the scale's bands are not needed there, and a
// band for 1 alone leaves -1 and 0 without text.
TEST(PracticeProtocolTest, TheBlocksFeedbackSaysWhichAnswersNeedAText) {
  json j = DemoWithPractice();
  j["blocks"][1]["practice"]["feedback"] = json::array({{{"min", 1}, {"max", 1}, {"text", "A"}}});
  auto p = study::ParseProtocol(j.dump(), "practice.json");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("$.blocks[1].practice.feedback: no text for the answer -1"),
            std::string::npos)
      << p.status().message();
}

// Before the block's questions; the block's questions keep their positions.
TEST(PracticeProtocolTest, ThePracticeComesBeforeItsBlock) {
  const study::Protocol p = Parsed(DemoWithPractice());
  const auto steps = study::PlanSteps(p, {1, 0, 2});
  std::vector<std::pair<study::StepKind, int>> seen;  // kind, block position
  for (const auto& s : steps)
    if (s.block_position.has_value()) seen.emplace_back(s.kind, s.block_position.value());
  const auto practice = study::StepKind("practice"), query = study::StepKind("query");
  ASSERT_GE(seen.size(), 8u);
  EXPECT_EQ(seen[0], std::pair(practice, 0));  // block 1 (soft choice) is shown first
  EXPECT_EQ(seen[1], std::pair(query, 0));
  EXPECT_EQ(seen[7], std::pair(practice, 1));  // 5 queries and a rating later: block 0's
  EXPECT_EQ(seen[8], std::pair(query, 1));
  EXPECT_EQ(std::count_if(steps.begin(), steps.end(),
                          [&](const study::PlannedStep& s) { return s.kind == practice; }),
            2);
  EXPECT_EQ(study::ShownQuestions(p, study::BlockIndex(0)), 5);  // not one of the block's questions
}

TEST(PracticeProtocolTest, ATrajectoryOutsideTheSetIsRefusedWhenTheStudyOpens) {
  json j = DemoWithPractice();
  j["blocks"][0]["practice"]["b"] = "no_such_trajectory";
  const study::Protocol p = Parsed(j);
  const auto unknown = study::FindUnknownTrajectory(p, SetFor(p));
  ASSERT_TRUE(unknown.has_value());
  EXPECT_EQ(unknown->field, "blocks[0].practice.b");
  EXPECT_EQ(unknown->id, "no_such_trajectory");
}

// A participant through the engine: the practice is shown as a query with its title, its answer
// is answered back in the protocol's words, stored in practice_answers and exported, and the
// block learns from its five queries only.
TEST(PracticeEngineTest, FeedbackInTheProtocolsWordsStoredApartNeverLearnedFrom) {
  EngineHarness harness(WithoutAnswerFloor(WithLightSampler(Parsed(DemoWithPractice()))),
                        "engine_practice");
  const std::string token = harness.Register();
  json step = harness.engine().CurrentStep(token).value();
  std::vector<std::string> feedback, titles;
  int queries = 0;
  while (step["kind"] != "complete") {
    const bool practice = step["kind"] == "query" && step["query"].contains("practice");
    if (practice) titles.push_back(step["query"]["practice"]["title"]);
    if (step["kind"] == "query" && !practice) ++queries;
    auto reply = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                             harness.AnswerFor(step, practice ? -0.4 : 0.5));
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    EXPECT_EQ(reply->fields.contains("practice"), practice);
    if (practice) {
      feedback.push_back(reply->fields["practice"]["feedback"]);
      // Its reply lost, the same request again: the same text, nothing stored twice.
      auto again = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                               harness.AnswerFor(step, -0.4));
      ASSERT_TRUE(again.ok()) << again.status().message();
      EXPECT_EQ(again->fields, reply->fields);
      EXPECT_EQ(again->next["id"], reply->next["id"]);
    }
    step = reply->next;
  }
  EXPECT_EQ(queries, 16);  // 15 and the validation block's attention check
  ASSERT_EQ(titles.size(), 2u);
  // The soft-choice block rounds -0.4 to 0 (AnswerFor): About equal; the scale's -0.4 prefers B.
  std::vector<std::string> expected = {"You said you prefer {B}.", "You chose About equal."};
  if (titles[0] != "Practice: how the slider works") std::swap(expected[0], expected[1]);
  EXPECT_EQ(feedback, expected);

  auto db = store::Database::Open(harness.database_path()).value();
  auto count = [&](const std::string& sql) {
    auto s = db->Prepare(sql).value();
    EXPECT_TRUE(s.Step().value());
    return s.ColumnInt(0);
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM practice_answers"), 2);
  EXPECT_EQ(count("SELECT COUNT(*) FROM steps WHERE kind = 'practice'"), 2);
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers"), 15);  // the queries only
  // Each learning block's posterior snapshots count its 5 queries, from 1: none for a practice.
  EXPECT_EQ(count("SELECT MAX(answer_count) FROM posterior_snapshots"), 5);
  EXPECT_EQ(count("SELECT COUNT(*) FROM posterior_snapshots"), 10);

  bool exported = false;
  const std::vector<store::Table> tables = harness.engine().ExportTables().value();
  for (const store::Table& table : tables) {
    if (table.name != "practice_answers") continue;
    exported = true;
    ASSERT_EQ(table.rows.size(), 2u);
    const auto column = [&](const std::string& name) {
      return static_cast<size_t>(std::find(table.columns.begin(), table.columns.end(), name) -
                                 table.columns.begin());
    };
    ASSERT_LT(column("feedback_text"), table.columns.size());
    ASSERT_EQ(table.docs.size(), table.columns.size());  // every column in the codebook
    std::vector<std::string> texts;
    for (const auto& row : table.rows)
      texts.push_back(std::get<std::string>(row[column("feedback_text")]));
    std::vector<std::string> sorted_expected = expected, sorted_texts = texts;
    std::sort(sorted_expected.begin(), sorted_expected.end());
    std::sort(sorted_texts.begin(), sorted_texts.end());
    EXPECT_EQ(sorted_texts, sorted_expected);
    EXPECT_EQ(std::get<std::string>(table.rows[0][column("trajectory_a")]).substr(0, 1), "d");
  }
  EXPECT_TRUE(exported);
}

// Before a validation block (random pairs, fixed per participant) the practice prefetches the
// block's first question's videos; before an information-gain block, whose first pair is chosen
// when it is shown, it has none.
TEST(PracticeEngineTest, ThePracticePrefetchesTheBlocksFirstQuestionWhenItIsKnown) {
  json j = DemoWithPractice();
  j["blocks"][2]["practice"] = j["blocks"][0]["practice"];
  EngineHarness harness(WithoutAnswerFloor(WithLightSampler(Parsed(j))), "engine_prefetch");
  const std::string token = harness.Register();
  json step = harness.engine().CurrentStep(token).value();
  std::map<std::string, json> practice_of;  // block id -> the practice step
  while (step["kind"] != "complete") {
    if (step["kind"] == "query" && step["query"].contains("practice"))
      practice_of[step["query"]["block"]["id"]] = step;
    else if (step["kind"] == "query" && step["query"]["index"] == 0 &&
             step["query"]["block"]["id"] == "validation") {
      ASSERT_TRUE(practice_of["validation"].contains("prefetch"));
      EXPECT_EQ(practice_of["validation"]["prefetch"][0], step["query"]["a"]["video"]);
      EXPECT_EQ(practice_of["validation"]["prefetch"][1], step["query"]["b"]["video"]);
    }
    auto reply = harness.engine().SubmitStep(token, step["id"].get<std::string>(),
                                             harness.AnswerFor(step, 0.5));
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    step = reply->next;
  }
  ASSERT_EQ(practice_of.size(), 3u);
  EXPECT_FALSE(practice_of["scale_information"].contains("prefetch"));
}

// Every registered kind declares a plain word of its own, and is found by it; the store is told
// the words in registration order (the codebook's values of a step's kind).
TEST(StepRegistryTest, EveryKindDeclaresAPlainWordOfItsOwn) {
  std::vector<std::string> words;
  for (const study::StepType* type : study::StepTypes()) {
    const std::string word(study::ToString(type->kind()));
    EXPECT_TRUE(study::ParseStepKind(word).ok()) << word;
    EXPECT_EQ(std::count(words.begin(), words.end(), word), 0) << word;
    EXPECT_EQ(study::FindStepType(type->kind()), type) << word;
    words.push_back(word);
  }
  EXPECT_EQ(study::StoredStepKinds().words, words);
  EXPECT_EQ(study::FindStepType(study::StepKind("video")), nullptr);
}

// The store is told the kinds from the registration table: every kind's table, and as a block's
// questions (whose times are a block's seconds) the kinds placed among them; each kind's steps
// are planned at its place only.
TEST(StepRegistryTest, TheStoreIsToldTheBlocksQuestionsByTheirPlace) {
  const store::StepKinds kinds = study::StoredStepKinds();
  EXPECT_EQ(kinds.tables, study::StepTables());
  EXPECT_EQ(std::set<std::string>(kinds.block_questions.begin(), kinds.block_questions.end()),
            (std::set<std::string>{"query", "attention_check"}));
  const study::Protocol protocol = ShippedProtocol("demo_driver");
  std::vector<int> order(protocol.blocks.size());
  for (size_t b = 0; b < order.size(); ++b) order[b] = static_cast<int>(b);
  for (const study::PlannedStep& step : study::PlanSteps(protocol, order)) {
    const bool in_block = study::StepTypeFor(step.kind).place() == study::PlanPlace::kInBlock;
    EXPECT_EQ(std::count(kinds.block_questions.begin(), kinds.block_questions.end(),
                         study::ToString(step.kind)),
              in_block ? 1 : 0);
  }
  // The words become SQL text literals, quotes doubled.
  EXPECT_EQ(store::SqlTextList({"query", "o'k"}), "'query', 'o''k'");
  EXPECT_EQ(store::SqlTextList({}), "NULL");
}

// A kind's top-level protocol section is read by the kind (StepType::ParseSection): a wrong
// value is refused at the section's path, a missing required one names its key, and the parser
// knows every kind's key.
TEST(StepRegistryTest, EachKindReadsItsOwnProtocolSection) {
  int sections = 0;
  for (const study::StepType* type : study::StepTypes()) {
    const auto section = type->section();
    if (!section) continue;
    ++sections;
    const std::string key = section->key;
    json wrong = Demo();
    wrong[key] = 12345;  // no section is a number
    auto parsed = study::ParseProtocol(wrong.dump(), "p.json", "");
    ASSERT_FALSE(parsed.ok()) << key;
    EXPECT_NE(parsed.status().message().find("$." + key + ": expected"), std::string::npos)
        << parsed.status().message();
    json absent = Demo();
    absent.erase(key);
    parsed = study::ParseProtocol(absent.dump(), "p.json", "");
    EXPECT_EQ(parsed.ok(), section->required == nullptr) << key;
    if (section->required) {
      EXPECT_NE(parsed.status().message().find("missing required field '" + key + "'"),
                std::string::npos)
          << parsed.status().message();
    }
  }
  EXPECT_EQ(sections, 7);  // consent, instructions, quiz, preference form, rating, survey, end
}

}  // namespace
}  // namespace scalestudy::testing
