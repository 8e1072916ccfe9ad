// The paper's dependent measures for one participant (section 6): for each learning block, the
// validation log-likelihood log P(D_validation | D) under the posterior learned from that block's
// answers, the block's Likert rating of its learned optimum, and the post-survey's Likert answers
// (easiness and expressiveness of each feedback type).
#ifndef SERVER_ANALYSIS_STUDY_MEASURES_H_
#define SERVER_ANALYSIS_STUDY_MEASURES_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "learner/posterior.h"
#include "store/posterior_store.h"
#include "store/study_results.h"
#include "study/protocol.h"
#include "study/study_learner.h"

namespace scalestudy::analysis {

// A learning block of the protocol: one condition of the within-subject design.
struct Condition {
  int block_index = 0;
  std::string block_id;
  std::string feedback;   // "scale" or "soft_choice"
  std::string algorithm;  // "information", "regret" or "random"
  std::string label;      // e.g. "Scale - Information Gain" (the paper's figure labels)
};
std::vector<Condition> LearningConditions(const study::Protocol& protocol);

// The protocol's post-survey Likert fields, in order.
std::vector<std::string> SurveyLikertFields(const study::Protocol& protocol);

struct ParticipantMeasures {
  std::int64_t participant_id = 0;
  std::optional<std::string> label;
  std::string status;
  // By learning block index; present when that block and every validation block are complete.
  std::map<int, double> validation_log_likelihood;
  std::map<int, int> rating;             // by learning block index, 1 .. 5
  std::map<std::string, double> survey;  // post-survey Likert field id -> 1 .. k
  int protocol_version = 1;              // the protocol version they were served
  // What the exclusion rules read (exclusions.h).
  std::optional<std::string> condition, prolific_pid;
  bool preview = false;
  std::optional<double> seconds_to_complete;
  std::optional<double> median_response_ms;  // over the answered queries that have rt_ms
  int attention_checks_failed = 0;
};

// Where a learning block's final posterior comes from.
enum class PosteriorSource {
  // The samples stored with the block's last answer (the posterior the study used), replaying
  // the block's answers only where none are stored.
  kStoredOrReplay,
  // Always replay the block's answers with the participant's seed (study_learner.h): the same
  // posterior, bit for bit, as the study computed; a check of the stored samples.
  kReplay,
};

// A participant's answered query as the learner takes it: the protocol block it belongs to, its
// position in the participant's order, its role, and (p, q, level) on that block's scale.
struct LearnerAnswer {
  int block_index = 0;
  int block_position = 0;
  study::BlockRole role = study::BlockRole::kLearning;
  learner::Answer answer;
};
// The participant's answers in the order answered; an error names the participant for an answer
// of an unknown block position or a trajectory that is not in `set`.
base::StatusOr<std::vector<LearnerAnswer>> LearnerAnswers(
    const study::Protocol& protocol, const store::ParticipantResults& participant,
    const learner::TrajectorySet& set);

// The participant's ids, status and what the exclusion rules read, without measuring anything
// (the dashboard's exclusions and Prolific approvals).
ParticipantMeasures FactsOf(const store::ParticipantResults& participant);

// `snapshots` are the participant's posterior snapshots (PosteriorStore::LoadPosteriorSnapshots).
base::StatusOr<ParticipantMeasures> MeasureParticipant(
    const study::Protocol& protocol, const study::StudyLearner& learner,
    const store::ParticipantResults& participant,
    const std::vector<store::PosteriorSnapshotRow>& snapshots, PosteriorSource source);

// Every participant of the study (completed ones only unless `include_incomplete`; previews only
// with `include_previews`; of protocol version `protocol_version` only when it is set) measured,
// read on `db` (safe while the server runs).
base::StatusOr<std::vector<ParticipantMeasures>> MeasureStudy(
    store::Database& db, const study::Protocol& protocol, const study::StudyLearner& learner,
    PosteriorSource source, bool include_incomplete, bool include_previews = false,
    std::optional<int> protocol_version = std::nullopt);

// The samples of a stored snapshot (migration 0003's samples_json format).
base::StatusOr<learner::Posterior> ParseStoredSamples(const std::string& samples_json,
                                                      int dimension);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_STUDY_MEASURES_H_
