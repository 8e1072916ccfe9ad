// A participant's steps as rows and as the JSON the pages are given: making the next step (its
// payload from its step type) and presenting a shown one (docs/api.md, "Steps").
#ifndef SERVER_STUDY_STEP_VIEWS_H_
#define SERVER_STUDY_STEP_VIEWS_H_

#include <nlohmann/json.hpp>
#include <optional>

#include "base/status.h"
#include "store/participant_store.h"
#include "study/session.h"
#include "study/steps/step_type.h"
#include "study/study_context.h"

namespace scalestudy::study {

// A step made before its transaction: the row (shown_at still empty) and what its kind stores
// of it once the row is (StepPayload::served).
struct NewStep {
  store::StepRow row;
  StepRowsWrite served;
};

// The step at plan position `index` of `session` (the plan's end instead, when `ended_early`), with
// a new random public id. `posterior` is the step's block posterior, asked for only by step types
// that learn.
base::StatusOr<NewStep> MakeStep(const StudyContext& study, const Session& session, int index,
                                 bool ended_early, const PosteriorSource& posterior);

// The JSON of the shown step `index` of `session`: its payload with id, kind (as shown), index,
// total and withdrawal, and its step type's live state when it is the current step.
nlohmann::json StepJson(const StudyContext& study, const Session& session, int index);
// What a timed-out participant (participants.max_minutes) is shown instead of any step: the end,
// {"kind": "complete", "complete": {"timed_out": true}}; nothing of it is stored.
nlohmann::json TimedOutStepJson(const StudyContext& study, const Session& session);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEP_VIEWS_H_
