// What the learner makes of participants' answers: the posterior snapshots after each learning
// answer (the answers themselves are the query kind's table, study/steps/query_tables.h). On one
// connection, inside the caller's Transaction.
#ifndef SERVER_STORE_POSTERIOR_STORE_H_
#define SERVER_STORE_POSTERIOR_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::store {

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

class PosteriorStore {
 public:
  explicit PosteriorStore(Database& db) : db_(db) {}

  Status InsertPosteriorSnapshot(std::int64_t participant_id, const PosteriorSnapshotRow& row);
  // A participant's snapshots, by block position and answer count.
  StatusOr<std::vector<PosteriorSnapshotRow>> LoadPosteriorSnapshots(std::int64_t participant_id);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_POSTERIOR_STORE_H_
