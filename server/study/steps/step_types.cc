#include "study/steps/step_types.h"

#include <algorithm>
#include <array>
#include <cstdlib>

namespace scalestudy::study {
namespace {

// The registration table: one line per kind. Its order is the plan's within a place (PlanPlace):
// the opening's steps, a block's questions at equal query counts (an attention check before the
// query it precedes), the closing's.
const std::array<const StepType*, 10>& Registered() {
  static const std::array<const StepType*, 10> types = {
      &ConsentStepType(),  &InstructionsStepType(),   &QuizStepType(),  &FormStepType(),
      &PracticeStepType(), &AttentionCheckStepType(), &QueryStepType(), &RatingStepType(),
      &SurveyStepType(),   &CompleteStepType()};
  return types;
}

}  // namespace

std::span<const StepType* const> StepTypes() { return Registered(); }

const StepType* FindStepType(const StepKind& kind) {
  for (const StepType* type : Registered())
    if (type->kind() == kind) return type;
  return nullptr;
}

const StepType& StepTypeFor(const StepKind& kind) {
  if (const StepType* type = FindStepType(kind)) return *type;
  std::abort();  // callers pass planned or checked kinds: an unknown one here is a bug
}

std::optional<UnknownTrajectory> FindUnknownTrajectory(const Protocol& protocol,
                                                       const learner::TrajectorySet& set) {
  for (size_t b = 0; b < protocol.blocks.size(); ++b)
    for (const StepType* type : Registered())
      for (const auto& [path, id] : type->TrajectoryIds(protocol.blocks[b]))
        if (set.IndexOf(id) < 0)
          return UnknownTrajectory{"blocks[" + std::to_string(b) + "]." + path, id};
  return std::nullopt;
}

std::vector<const store::StepTable*> StepTables() {
  std::vector<const store::StepTable*> tables;
  const auto add = [&](const store::StepTable* table) {
    if (table && std::find(tables.begin(), tables.end(), table) == tables.end())
      tables.push_back(table);
  };
  for (const StepType* type : Registered()) {  // once each: the form and the survey share one
    if (const store::StepTable* table = type->table()) {
      add(table->joined);  // first: its rows are the foreign keys of the table's
      add(table);
    }
  }
  return tables;
}

store::StepKinds StoredStepKinds() {
  store::StepKinds kinds{{}, StepTables(), {}};
  for (const StepType* type : Registered()) {
    kinds.words.emplace_back(ToString(type->kind()));
    for (store::ParticipantColumn& column : type->participant_columns())
      kinds.participant_columns.push_back(std::move(column));
    if (type->place() == PlanPlace::kInBlock)
      kinds.block_questions.emplace_back(ToString(type->kind()));
  }
  return kinds;
}

}  // namespace scalestudy::study
