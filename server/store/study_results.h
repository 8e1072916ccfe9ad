// What the analysis (`scalestudy analyze`) and the experimenters' dashboard read about a study's
// participants: progress and block order, in one query per table; and what the step kinds file
// from their own tables (StepTable::file_results: answered queries with their timings, ratings,
// post-survey responses, attention checks). Reads only; safe while the server runs.
#ifndef SERVER_STORE_STUDY_RESULTS_H_
#define SERVER_STORE_STUDY_RESULTS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "store/database.h"
#include "vocabulary/step_kind.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::store {

struct AnsweredQueryResult {
  int block_position = 0;
  int query_index = 0;
  study::BlockRole role = study::BlockRole::kLearning;
  study::FeedbackKind feedback = study::FeedbackKind::kScale;
  study::Algorithm algorithm = study::Algorithm::kRandom;
  std::string trajectory_a, trajectory_b;
  int level = 0;
  double value = 0.0;  // -1 + level * epsilon; > 0 prefers A
  std::optional<std::int64_t> rt_ms, replays;
  std::optional<double> slider_start, score;
  std::optional<bool> moved;
  std::string shown_at, received_at;
};

// An answered attention check: where it was shown (block position in the participant's order,
// its index in the block's attention_checks), the answer (in [-1, 1], > 0 prefers A) and whether
// it passed.
struct AttentionCheckResult {
  int block_position = 0;
  int check_index = 0;
  double value = 0.0;
  bool passed = false;
};

struct ParticipantResults {
  std::int64_t id = 0;
  std::optional<std::string> label, prolific_pid;
  std::optional<std::string> condition;  // the between-subject condition's id, if any
  bool preview = false;                  // a preview link's participant
  int protocol_version = 1;              // the protocol version they were served
  study::ParticipantStatus status = study::ParticipantStatus::kStarted;
  int current_step = 0;
  std::optional<study::StepKind> current_kind;  // of the step shown now (none before the first)
  std::uint64_t seed = 0;
  std::int64_t counterbalance_slot = 0;
  std::string created_at, last_seen_at;
  std::optional<std::string> completed_at;
  std::int64_t idle_seconds = 0;               // since last seen, by the database's clock
  std::optional<double> seconds_to_complete;   // registration to completion (participant_timing.h)
  std::vector<double> block_seconds;           // per block in the participant's order, answered
  std::vector<int> block_order;                // position -> the protocol's block index
  std::vector<AnsweredQueryResult> answers;    // in the order answered
  std::vector<std::pair<int, int>> ratings;    // (block position, rating 1..5)
  std::vector<std::string> post_surveys_json;  // post-survey responses (JSON objects)
  std::vector<AttentionCheckResult> attention_checks;  // in the order answered
  int attention_checks_passed = 0, attention_checks_failed = 0;
};

// The study's participants by id, or only `participant_id` when given (empty if not found);
// their block seconds are over the steps of `kinds`' block questions, and each of `kinds`'
// tables with a file_results is filed into them.
struct StepKinds;  // step_table.h
StatusOr<std::vector<ParticipantResults>> LoadParticipantResults(
    Database& db, const std::string& study_id, const StepKinds& kinds,
    std::optional<std::int64_t> participant_id = std::nullopt);

// How many participants of the study were deleted, by reason.
StatusOr<std::vector<std::pair<study::DeletionReason, std::int64_t>>> DeletionCounts(
    Database& db, const std::string& study_id);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STUDY_RESULTS_H_
