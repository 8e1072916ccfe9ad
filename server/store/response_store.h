// What participants answer and what the learner makes of it: the queries shown, their answers
// and the posterior snapshots after each learning answer (the kinds with a table
// of their own write it through step_table.h). On one connection, inside the caller's
// Transaction.
#ifndef SERVER_STORE_RESPONSE_STORE_H_
#define SERVER_STORE_RESPONSE_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::store {

struct QueryRow {
  int block_position = 0;
  int query_index = 0;
  study::BlockRole role = study::BlockRole::kLearning;
  study::FeedbackKind feedback = study::FeedbackKind::kScale;
  double epsilon = 0.1;
  study::Algorithm algorithm = study::Algorithm::kInformationGain;
  std::string trajectory_a, trajectory_b;
  double score = 0.0;
};

struct AnswerRow {
  int level = 0;
  double value = 0.0;
  std::optional<std::int64_t> rt_ms;
  std::optional<double> slider_start;
  std::optional<bool> moved;
  std::optional<std::int64_t> replays;
  std::string meta_json;
  std::optional<std::string> posterior_mean_w_json;
  std::optional<double> posterior_mean_alpha, acceptance_rate;
  double query_score = 0.0;
  std::optional<double> posterior_mean_sigma;  // learned sigma only (migration 0009)
};

// The posterior of a learning block after `answer_count` answers (posterior_snapshots).
struct PosteriorSnapshotRow {
  int block_position = 0;
  int answer_count = 0;
  std::string mean_w_json, sd_w_json;  // JSON arrays of d numbers
  double mean_alpha = 0.0, sd_alpha = 0.0;
  double step_size = 0.0;
  std::optional<std::string> samples_json;     // the block's last answer only (migration 0003)
  std::optional<double> mean_sigma, sd_sigma;  // learned sigma only (migration 0009)
};

// A learning block's answered query, for replaying its posterior.
struct AnsweredQuery {
  int block_position = 0;
  int query_index = 0;
  std::string trajectory_a, trajectory_b;
  int level = 0;
};

class ResponseStore {
 public:
  explicit ResponseStore(Database& db) : db_(db) {}

  Status InsertQuery(std::int64_t step_id, const QueryRow& query);
  StatusOr<QueryRow> LoadQuery(std::int64_t step_id);
  Status InsertAnswer(std::int64_t step_id, const AnswerRow& answer);
  // The answered learning queries of a participant, by block position then query index.
  StatusOr<std::vector<AnsweredQuery>> LoadLearningAnswers(std::int64_t participant_id);

  Status InsertPosteriorSnapshot(std::int64_t participant_id, const PosteriorSnapshotRow& row);
  // A participant's snapshots, by block position and answer count.
  StatusOr<std::vector<PosteriorSnapshotRow>> LoadPosteriorSnapshots(std::int64_t participant_id);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_RESPONSE_STORE_H_
