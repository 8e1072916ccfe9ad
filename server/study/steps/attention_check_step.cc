// An attention check (protocol.h's AttentionCheck): a pair with a known answer, shown exactly
// like the block's queries (the page and the API say "query"; only the server knows), answered
// with the block's feedback. It is never learned from and never scored as validation: its answer
// goes to attention_checks with whether it passed.
#include <cmath>

#include "store/study_results.h"
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;
using protocol_parsing::Node;

// The block's "attention_checks": [{"after_query", "a", "b", "expect", "tolerance"}, ...].
base::Status ParseAttentionChecks(const Node& list, Block& block) {
  SCALESTUDY_RETURN_IF_ERROR(list.ExpectArray());
  for (size_t i = 0; i < list.value().size(); ++i) {
    const Node c = list.At(i);
    SCALESTUDY_RETURN_IF_ERROR(c.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(c.OnlyKeys({"after_query", "a", "b", "expect", "tolerance"}));
    AttentionCheck check;
    SCALESTUDY_RETURN_IF_ERROR(c.Read(check.after_query, "after_query", true));
    SCALESTUDY_RETURN_IF_ERROR(c.Read(check.a, "a", true));
    SCALESTUDY_RETURN_IF_ERROR(c.Read(check.b, "b", true));
    SCALESTUDY_RETURN_IF_ERROR(c.ReadWord(check.expect, "expect", true, ParseAttentionExpectation));
    if (check.after_query < 1 || check.after_query > block.queries)
      return c["after_query"].Error("must be in [1, " + std::to_string(block.queries) +
                                    "] (the check follows that many of the block's queries)");
    if (check.expect != AttentionExpectation::kEqual && check.a == check.b)
      return c["expect"].Error("a check expecting \"" + std::string(ToString(check.expect)) +
                               "\" needs two different trajectories (a clearly dominated pair)");
    if (c.Has("tolerance")) {
      if (check.expect != AttentionExpectation::kEqual)
        return c["tolerance"].Error(
            "only a check expecting \"equal\" has a tolerance (an \"a\" or \"b\" check passes "
            "when the answer prefers that side)");
      SCALESTUDY_RETURN_IF_ERROR(c.Read(check.tolerance, "tolerance", true));
      if (!(check.tolerance >= 0 && check.tolerance <= 1))
        return c["tolerance"].Error(
            "must be in [0, 1] (how far from the slider's centre an answer still says "
            "\"about equal\")");
    }
    block.attention_checks.push_back(std::move(check));
  }
  return base::Status::Ok();
}

// "equal": within the check's tolerance of 0 (a slider is hard to set exactly at its centre); a
// soft choice must be the About-equal button (its other answers are -1 and 1).
bool Passed(const AttentionCheck& check, double value) {
  switch (check.expect) {
    case AttentionExpectation::kA:
      return value > 0;  // SIGN CONVENTION: positive prefers A
    case AttentionExpectation::kB:
      return value < 0;
    case AttentionExpectation::kEqual:
      return std::abs(value) <= check.tolerance + 1e-9;
  }
  return false;
}

class AttentionCheckStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("attention_check"); }
  StepKind shown_as() const override { return QueryStepType().kind(); }

  const char* block_key() const override { return "attention_checks"; }
  base::Status ParseBlockFragment(const Node& fragment, Block& block) const override {
    return ParseAttentionChecks(fragment, block);
  }
  std::vector<std::pair<std::string, std::string>> TrajectoryIds(
      const Block& block) const override {
    std::vector<std::pair<std::string, std::string>> ids;
    for (size_t c = 0; c < block.attention_checks.size(); ++c) {
      const std::string at = "attention_checks[" + std::to_string(c) + "].";
      ids.emplace_back(at + "a", block.attention_checks[c].a);
      ids.emplace_back(at + "b", block.attention_checks[c].b);
    }
    return ids;
  }

  // Among the block's questions, each after its after_query-th query.
  PlanPlace place() const override { return PlanPlace::kInBlock; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    const Block& block = at.protocol.blocks[at.block_index.at()];
    for (int c = 0; c < static_cast<int>(block.attention_checks.size()); ++c)
      steps.push_back({kind(), at.block_position, at.block_index,
                       QueryIndex(block.attention_checks[c].after_query), c});
  }

  std::optional<std::pair<int, int>> KnownPair(const StepContext& shown,
                                               const PlannedStep& next) const override {
    const AttentionCheck& check = shown.study.protocol()
                                      .blocks[next.block_index.at()]
                                      .attention_checks[static_cast<size_t>(next.check_index)];
    return std::pair{shown.study.set().IndexOf(check.a), shown.study.set().IndexOf(check.b)};
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const AttentionCheck& check = CheckOf(context);
    const int a = context.study.set().IndexOf(check.a), b = context.study.set().IndexOf(check.b);
    if (a < 0 || b < 0)  // FindUnknownTrajectory checked them
      return base::Status::Internal("attention check names a trajectory not in the set");
    StepPayload out;
    out.payload["query"] = QueryPayload(context.study, context.planned, a, b);
    if (auto prefetch = NextQuestionPrefetch(context)) out.payload["prefetch"] = *prefetch;
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    auto answer = ParseBlockAnswer(context, body);
    if (!answer.ok()) return answer.status();
    const AttentionCheck& check = CheckOf(context);
    // In the table's stored columns' order (Table()).
    std::vector<store::Cell> row = {std::int64_t{context.planned.block_position.value()},
                                    std::int64_t{context.planned.check_index},
                                    check.a,
                                    check.b,
                                    std::string(ToString(check.expect)),
                                    answer->value,
                                    std::int64_t{answer->level},
                                    std::int64_t{Passed(check, answer->value)},
                                    store::Cell(),
                                    answer->meta.dump()};
    if (answer->rt_ms) row[8] = std::int64_t{*answer->rt_ms};
    StepWrite out;
    out.write = [row = std::move(row)](store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, Table(), step_id, row);
    };
    return out;
  }

  const store::StepTable* table() const override { return &Table(); }

 private:
  // attention_checks, as migrations/0007 creates it; exported after the quiz attempts, and
  // counted in the participants' export.
  static const store::StepTable& Table() {
    using store::ValueType;
    static const store::StepTable table{
        "attention_checks",
        "one row per answered attention check",
        {store::BlockPositionColumn(),
         store::BlockIdColumn("query.block.id"),
         {"check_index",
          {ValueType::kInteger, "", "the check's index in its block's attention_checks, from 0"}},
         {"trajectory_a", {ValueType::kText, "", "the trajectory id shown as A"}},
         {"trajectory_b", {ValueType::kText, "", "the trajectory id shown as B"}},
         {"expect",
          {ValueType::kText, "", "the answer the check expects", WordsOf<AttentionExpectation>()}},
         {"response",
          {ValueType::kNumber, "", "the answer in [-1, 1]; > 0 prefers A"},
          store::StepColumnSource::kStored,
          "value"},
         {"level", {ValueType::kInteger, "", "the answer's index on the slider's grid, from 0"}},
         {"passed", {ValueType::kBoolean, "", "1 when the answer is the expected one", {"0", "1"}}},
         {"rt_ms", {ValueType::kInteger, "ms", "the page's response time"}},
         {"meta",
          {ValueType::kJson, "", "every measurement the page sent with the answer"},
          store::StepColumnSource::kStored,
          "meta_json"},
         store::ShownAtColumn("the check"),
         store::AnsweredAtColumn(),
         store::ServerMsColumn()},
        "quiz_attempts",
        "",
        {{"attention_checks_passed", "attention checks passed", "passed", 1},
         {"attention_checks_failed", "attention checks failed", "passed", 0}},
        FileCheck};
    return table;
  }

  // A stored check, for the dashboard and the analysis.
  static base::Status FileCheck(store::ParticipantResults& participant,
                                const std::vector<store::Cell>& row) {
    const std::int64_t* position = store::IntegerCell(Table(), row, "block_position");
    const std::int64_t* check = store::IntegerCell(Table(), row, "check_index");
    const std::int64_t* passed = store::IntegerCell(Table(), row, "passed");
    const std::optional<double> value = store::NumberCell(Table(), row, "value");
    if (!position || !check || !passed || !value)
      return base::Status::Error(
          "an attention_checks row has no position, index, answer or outcome");
    (*passed != 0 ? participant.attention_checks_passed : participant.attention_checks_failed) += 1;
    participant.attention_checks.push_back(
        {static_cast<int>(*position), static_cast<int>(*check), *value, *passed != 0});
    return base::Status::Ok();
  }

  static const AttentionCheck& CheckOf(const StepContext& context) {
    const Block& block = context.study.protocol().blocks[context.planned.block_index.at()];
    return block.attention_checks[static_cast<size_t>(context.planned.check_index)];
  }
};

}  // namespace

const StepType& AttentionCheckStepType() {
  static const AttentionCheckStep type;
  return type;
}

}  // namespace scalestudy::study
