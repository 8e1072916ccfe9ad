// A validation set made of named answers from several blocks (the paper's appendix, "Validation
// Set with Mixture Data"): e.g. the first 3 answers of the scale validation block and the last 3 of
// the soft-choice random block, scored under posteriors learned from the first k answers of each
// learning block, so that no answer is both learned from and validated on.
#ifndef SERVER_ANALYSIS_MIXED_VALIDATION_H_
#define SERVER_ANALYSIS_MIXED_VALIDATION_H_

#include <string>
#include <string_view>
#include <vector>

#include "analysis/study_measures.h"
#include "base/status.h"
#include "store/study_results.h"
#include "study/protocol.h"
#include "study/study_learner.h"

namespace scalestudy::analysis {

// Answers `first` .. `last` (1-based, inclusive, in the order answered) of block `block_id`.
struct ValidationPart {
  std::string block_id;
  int first = 1, last = 1;
};

struct MixedValidationSpec {
  std::vector<ValidationPart> parts;
  int learn_from = 0;  // k: each learning block's posterior from its first k answers
};

// "validation:1-3,soft_random:8-10" and k; an error (field "mixed-validation" or "first-answers")
// names the part: an unknown block, a range outside the block's queries, k outside [1, queries] of
// a learning block, or a learning block whose first k answers are also in the validation set.
base::StatusOr<MixedValidationSpec> ParseMixedValidation(const study::Protocol& protocol,
                                                         std::string_view parts, int learn_from);

// Per participant who answered every named part and the first k answers of a learning block: the
// log-likelihood of the mixed validation set (each part under its own block's model) under the
// posterior of that block's first k answers, replayed with the participant's seed. Ratings and
// the survey are left empty.
base::StatusOr<std::vector<ParticipantMeasures>> MeasureOnMixedValidation(
    const study::Protocol& protocol, const study::StudyLearner& learner,
    const std::vector<store::ParticipantResults>& participants, const MixedValidationSpec& spec);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_MIXED_VALIDATION_H_
