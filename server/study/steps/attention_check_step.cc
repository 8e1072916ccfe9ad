// An attention check (protocol.h's AttentionCheck): a pair with a known answer, shown exactly
// like the block's queries (the page and the API say "query"; only the server knows), answered
// with the block's feedback. It is never learned from and never scored as validation: its answer
// goes to attention_checks with whether it passed.
#include <cmath>

#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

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
  StepKind kind() const override { return StepKind::kAttentionCheck; }
  StepKind shown_as() const override { return StepKind::kQuery; }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const AttentionCheck& check = CheckOf(context);
    const int a = context.study.set().IndexOf(check.a), b = context.study.set().IndexOf(check.b);
    if (a < 0 || b < 0)  // StudyLearner::Create checked them
      return base::Status::Internal("attention check names a trajectory not in the set");
    StepPayload out;
    out.payload["query"] = QueryPayload(context.study, context.planned, a, b);
    if (auto prefetch = NextQuestionPrefetch(context)) out.payload["prefetch"] = *prefetch;
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    if (base::Status s = CheckAnswerNotTooSoon(context); !s.ok()) return s;
    const Block& block = context.study.protocol().blocks[context.planned.block_index.at()];
    auto answer = ParseQueryResponse(body, block.feedback);
    if (!answer.ok()) return answer.status();
    const AttentionCheck& check = CheckOf(context);
    const store::AttentionCheckRow row{context.planned.block_position.value(),
                                       context.planned.check_index,
                                       check.a,
                                       check.b,
                                       check.expect,
                                       answer->level,
                                       answer->value,
                                       Passed(check, answer->value),
                                       answer->rt_ms,
                                       answer->meta.dump()};
    StepWrite out;
    out.write = [row](store::Stores& stores, std::int64_t step_id) {
      return stores.responses.InsertAttentionCheck(step_id, row);
    };
    return out;
  }

 private:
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
