// The detail of a kConflict that an answer gets (StudyEngine::SubmitStep): the participant's
// current step, which the HTTP layer sends beside the error as "current" (docs/api.md).
#ifndef SERVER_STUDY_CURRENT_STEP_DETAIL_H_
#define SERVER_STUDY_CURRENT_STEP_DETAIL_H_

#include <nlohmann/json.hpp>

namespace scalestudy::study {

struct CurrentStepDetail {
  nlohmann::json current;  // the step's JSON, as GET .../step gives it
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_CURRENT_STEP_DETAIL_H_
