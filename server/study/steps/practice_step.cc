// A practice question (a protocol block's "practice"): a fixed pair shown before the block's
// first question, answered with the block's feedback like its queries, and answered back with
// the protocol's words for that answer ("You said you strongly prefer {B}."), so participants
// see how the slider or the buttons read before their answers count. Never learned from, never
// scored: its answer goes to practice_answers (migrations/0017) with the text shown.
//
// Protocol: "practice": {"title": text, "a": id, "b": id,
//                        "feedback": [{"min": v, "max": v, "text": text}, ...]}
// where every answer the block's feedback allows lies in some [min, max] (the first such band's
// text is shown). API: shown as a query whose "query" has "practice": {"title"}; the answer's
// reply has "practice": {"feedback": text}.
#include <cmath>
#include <memory>

#include "learner/slider_scale.h"
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;
using protocol_parsing::Node;

struct FeedbackBand {
  double min = -1.0, max = 1.0;
  std::string text;
};

struct PracticeQuestion final : StepFragment {
  std::string title, a, b;
  std::vector<FeedbackBand> feedback;  // in the protocol's order: the first that holds wins
};

constexpr double kTolerance = 1e-9;  // grid values such as 0.3 are not exact in binary

// The text for `value`: the first band holding it. Null when none does (ParseFragment refuses
// such a protocol for every answer of the block's grid).
const std::string* FeedbackFor(const PracticeQuestion& practice, double value) {
  for (const FeedbackBand& band : practice.feedback)
    if (value >= band.min - kTolerance && value <= band.max + kTolerance) return &band.text;
  return nullptr;
}

base::Status ParseBands(const Node& list, PracticeQuestion& out) {
  SCALESTUDY_RETURN_IF_ERROR(list.ExpectArray());
  if (list.value().empty()) return list.Error("needs at least one {\"min\", \"max\", \"text\"}");
  for (size_t i = 0; i < list.value().size(); ++i) {
    const Node band = list.At(i);
    SCALESTUDY_RETURN_IF_ERROR(band.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(band.OnlyKeys({"min", "max", "text"}));
    FeedbackBand parsed;
    SCALESTUDY_RETURN_IF_ERROR(band.Read(parsed.min, "min", true));
    SCALESTUDY_RETURN_IF_ERROR(band.Read(parsed.max, "max", true));
    SCALESTUDY_RETURN_IF_ERROR(band.ReadText(parsed.text, "text", true));
    if (!(parsed.min >= -1 && parsed.max <= 1 && parsed.min <= parsed.max))
      return band.Error("needs -1 <= min <= max <= 1 (answers are in [-1, 1]; > 0 prefers A)");
    if (parsed.text.empty()) return band["text"].Error("must not be empty");
    out.feedback.push_back(std::move(parsed));
  }
  return base::Status::Ok();
}

class PracticeStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("practice"); }
  StepKind shown_as() const override { return QueryStepType().kind(); }

  const char* block_key() const override { return "practice"; }

  base::Status ParseBlockFragment(const Node& fragment, Block& block) const override {
    SCALESTUDY_RETURN_IF_ERROR(fragment.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(fragment.OnlyKeys({"title", "a", "b", "feedback"}));
    auto practice = std::make_shared<PracticeQuestion>();
    SCALESTUDY_RETURN_IF_ERROR(fragment.ReadText(practice->title, "title", true));
    SCALESTUDY_RETURN_IF_ERROR(fragment.Read(practice->a, "a", true));
    SCALESTUDY_RETURN_IF_ERROR(fragment.Read(practice->b, "b", true));
    if (practice->a == practice->b)
      return fragment["b"].Error("must differ from 'a' (a practice question compares two)");
    if (!fragment.Has("feedback"))
      return fragment.Error("missing required field 'feedback' ([{\"min\", \"max\", \"text\"}])");
    SCALESTUDY_RETURN_IF_ERROR(ParseBands(fragment["feedback"], *practice));
    // Every answer the block takes has its text (the block's feedback is read before this).
    const auto scale = learner::SliderScale::Scale(block.feedback.epsilon);
    for (int k = 0; k < scale.num_levels(); ++k) {
      const double value = std::round(scale.Level(k) * 1e9) / 1e9;
      if (!FeedbackFor(*practice, value))
        return fragment["feedback"].Error(
            "no text for the answer " + json(value).dump() +
            " (every answer of the block's feedback needs a band [min, max] holding it)");
    }
    block.fragments[kind()] = std::move(practice);
    return base::Status::Ok();
  }

  std::vector<std::pair<std::string, std::string>> TrajectoryIds(
      const Block& block) const override {
    const PracticeQuestion* practice = Of(block);
    if (!practice) return {};
    return {{"practice.a", practice->a}, {"practice.b", practice->b}};
  }

  // Before the block's questions, when it has one.
  PlanPlace place() const override { return PlanPlace::kBeforeBlock; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    if (Of(at.protocol.blocks[at.block_index.at()]))
      steps.push_back({kind(), at.block_position, at.block_index, QueryIndex(0)});
  }

  const store::StepTable* table() const override { return &Table(); }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const PracticeQuestion& practice = OfStep(context);
    const int a = context.study.set().IndexOf(practice.a);
    const int b = context.study.set().IndexOf(practice.b);
    if (a < 0 || b < 0)  // FindUnknownTrajectory checked them
      return base::Status::Internal("practice question names a trajectory not in the set");
    StepPayload out;
    out.payload["query"] = QueryPayload(context.study, context.planned, a, b);
    out.payload["query"]["practice"] = {{"title", practice.title}};
    // The block's first question, when its pair does not depend on answers yet to come.
    const auto first = BlockQuestions(context.study.protocol(), context.planned.block_position,
                                      context.planned.block_index);
    if (!first.empty())
      if (auto prefetch = PrefetchOf(context, first.front())) out.payload["prefetch"] = *prefetch;
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    auto answer = ParseBlockAnswer(context, body);
    if (!answer.ok()) return answer.status();
    const Block& block = context.study.protocol().blocks[context.planned.block_index.at()];
    const PracticeQuestion& practice = OfStep(context);
    const std::string* text = FeedbackFor(practice, answer->value);
    if (!text) return base::Status::Internal("practice question without a text for the answer");
    std::vector<store::Cell> row = {std::int64_t{context.planned.block_position.value()},
                                    block.id,
                                    practice.a,
                                    practice.b,
                                    std::string(ToString(block.feedback.kind)),
                                    answer->value,
                                    std::int64_t{answer->level},
                                    *text,
                                    answer->rt_ms ? store::Cell(*answer->rt_ms) : store::Cell(),
                                    answer->meta.dump()};
    StepWrite out;
    out.write = [row = std::move(row)](store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, Table(), step_id, row);
    };
    out.reply["practice"] = {{"feedback", *text}};
    return out;
  }

  // The same request again (its reply was lost): the same text.
  json ReplayReply(const StepContext& context, const json& stored) const override {
    const Block& block = context.study.protocol().blocks[context.planned.block_index.at()];
    auto answer = ParseQueryResponse(stored, block.feedback);
    const std::string* text = answer.ok() ? FeedbackFor(OfStep(context), answer->value) : nullptr;
    if (!text) return json::object();
    return {{"practice", {{"feedback", *text}}}};
  }

 private:
  static const PracticeQuestion* Of(const Block& block) {
    const auto it = block.fragments.find(PracticeStepType().kind());
    return it == block.fragments.end() ? nullptr
                                       : static_cast<const PracticeQuestion*>(it->second.get());
  }
  static const PracticeQuestion& OfStep(const StepContext& context) {
    return *Of(context.study.protocol().blocks[context.planned.block_index.at()]);
  }

  // practice_answers, as migrations/0017 creates it; the export adds the participant's ids,
  // preview and protocol version (study_export.h).
  static const store::StepTable& Table() {
    using store::ValueType;
    static const store::StepTable table{
        "practice_answers",
        "one row per answered practice question (never learned from)",
        {store::StepIndexColumn(),
         {"block_position",
          {ValueType::kInteger, "", "the block's position in the participant's block order"}},
         {"block", {ValueType::kText, "", "the block's id in the protocol"}},
         {"trajectory_a", {ValueType::kText, "", "the trajectory id shown as A"}},
         {"trajectory_b", {ValueType::kText, "", "the trajectory id shown as B"}},
         {"feedback",
          {ValueType::kText, "", "how it was answered (the block's)", WordsOf<FeedbackKind>()}},
         {"response", {ValueType::kNumber, "", "the answer in [-1, 1]; > 0 prefers A"}},
         {"level",
          {ValueType::kInteger, "",
           "the answer's index on the block's grid, from 0 at -1 (soft choice: 0 B, 1 about "
           "equal, 2 A)"}},
         {"feedback_text", {ValueType::kText, "", "the protocol's text shown for the answer"}},
         {"rt_ms", {ValueType::kInteger, "ms", "the page's response time"}},
         {"meta", {ValueType::kJson, "", "every measurement the page sent with the answer"}},
         store::ShownAtColumn(),
         store::AnsweredAtColumn(),
         store::ServerMsColumn()}};
    return table;
  }
};

}  // namespace

const StepType& PracticeStepType() {
  static const PracticeStep type;
  return type;
}

}  // namespace scalestudy::study
