#include "study/steps/step_types.h"

#include <cstdlib>

namespace scalestudy::study {

const StepType& StepTypeFor(StepKind kind) {
  switch (kind) {
    case StepKind::kConsent:
      return ConsentStepType();
    case StepKind::kInstructions:
      return InstructionsStepType();
    case StepKind::kQuiz:
      return QuizStepType();
    case StepKind::kForm:
      return FormStepType();
    case StepKind::kQuery:
      return QueryStepType();
    case StepKind::kAttentionCheck:
      return AttentionCheckStepType();
    case StepKind::kRating:
      return RatingStepType();
    case StepKind::kSurvey:
      return SurveyStepType();
    case StepKind::kComplete:
      return CompleteStepType();
  }
  std::abort();  // a StepKind without a step type is a bug
}

}  // namespace scalestudy::study
