// The step types, one per file in this folder, registered in step_types.cc (StepTypes()).
// Internal to the engine: code outside study/ uses step_type.h.
#ifndef SERVER_STUDY_STEPS_STEP_TYPES_H_
#define SERVER_STUDY_STEPS_STEP_TYPES_H_

#include "study/responses.h"
#include "study/steps/step_type.h"

namespace scalestudy::study {

const StepType& ConsentStepType();
const StepType& InstructionsStepType();
const StepType& QuizStepType();
const StepType& FormStepType();    // the preference form
const StepType& SurveyStepType();  // the post-survey
const StepType& QueryStepType();
const StepType& PracticeStepType();  // a query before a block, with feedback, never learned from
const StepType& AttentionCheckStepType();
const StepType& RatingStepType();
const StepType& CompleteStepType();

// A query's "query" payload (docs/api.md) for the query or attention check `planned`: the block,
// the question's position among the block's shown questions, the feedback, the pair `a`, `b`
// (set indices).
nlohmann::json QueryPayload(const StudyContext& study, const PlannedStep& planned, int a, int b);

// The videos of the question shown after this one in its block, when its pair does not depend
// on this answer (its kind's KnownPair), so the page can load them while this one is shown:
// [a.mp4, b.mp4]. That is an attention check, a validation query, or a query of a random learning
// block; an information-gain or max-regret query depends on the answer, so it has none.
std::optional<nlohmann::json> NextQuestionPrefetch(const StepContext& context);

// Refuses (kConflict, field "response") an answer that arrives sooner than the protocol's
// min_answer_ms after the step was served, by the server's clock: a double click that reached
// the next question. Nothing is stored; the page shows the question again.
base::Status CheckAnswerNotTooSoon(const AnswerContext& context);

// An answer to a question of a block (query, attention check, practice): not too soon
// (CheckAnswerNotTooSoon), then `body` read with the block's feedback (ParseQueryResponse).
base::StatusOr<QueryResponse> ParseBlockAnswer(const AnswerContext& context,
                                               const nlohmann::json& body);

// The videos of the question `next` (its kind's KnownPair), if they are known while the step of
// `shown` is on screen: [a.mp4, b.mp4].
std::optional<nlohmann::json> PrefetchOf(const StepContext& shown, const PlannedStep& next);

// The form fields as the pages are given them (form and survey steps).
nlohmann::json FieldsJson(const std::vector<FormField>& fields);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEPS_STEP_TYPES_H_
