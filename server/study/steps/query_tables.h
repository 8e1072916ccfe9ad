// The query kind's two tables (migrations/0001 creates them): `queries`, the pair served at a
// query step, written when the step is first served; and `answers`, the participant's answer to
// it, with the posterior after it in a learning block. The export joins them (answers.csv, every
// recruiter id, exported first); so do the dashboard's and the analysis' read model
// (store::ParticipantResults::answers) and the replay of a block's posterior.
#ifndef SERVER_STUDY_STEPS_QUERY_TABLES_H_
#define SERVER_STUDY_STEPS_QUERY_TABLES_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "store/database.h"
#include "store/step_table.h"
#include "study/block_indices.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::study {

const store::StepTable& QueriesTable();
const store::StepTable& AnswersTable();  // joins QueriesTable

// A row of QueriesTable: where the query is, how it is answered, the pair and the score the
// block's algorithm gave it (information gain in bits, eq. 13; regret, eq. 14; 0 for random).
struct ServedQuery {
  BlockPosition block_position;
  QueryIndex query_index;
  BlockRole role = BlockRole::kLearning;
  FeedbackKind feedback = FeedbackKind::kScale;
  double epsilon = 0.1;
  Algorithm algorithm = Algorithm::kInformationGain;
  std::string trajectory_a, trajectory_b;
  double score = 0.0;
};

// A row of AnswersTable: the answer on the slider's grid, what the page measured, and in a
// learning block the posterior's means and the sampler's acceptance rate after it.
struct StoredAnswer {
  int level = 0;
  double value = 0.0;  // -1 + level * epsilon
  std::optional<std::int64_t> rt_ms;
  std::optional<double> slider_start;
  std::optional<bool> moved;
  std::optional<std::int64_t> replays;
  std::string meta_json;
  std::optional<std::string> posterior_mean_w_json;
  std::optional<double> posterior_mean_alpha, posterior_mean_sigma, acceptance_rate;
  double query_score = 0.0;
};

// The rows as the tables store them (store::InsertStepTableRow).
std::vector<store::Cell> QueryCells(const ServedQuery& query);
std::vector<store::Cell> AnswerCells(const StoredAnswer& answer);

// The query served at step `step_id`; kNotFound when it has none.
base::StatusOr<ServedQuery> LoadServedQuery(store::Database& db, std::int64_t step_id);

// A learning block's answered query, for replaying its posterior.
struct AnsweredLearningQuery {
  int block_position = 0;
  std::string trajectory_a, trajectory_b;
  int level = 0;
};
// The participant's answered learning queries, by block position then query index.
base::StatusOr<std::vector<AnsweredLearningQuery>> LoadLearningAnswers(store::Database& db,
                                                                       std::int64_t participant_id);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEPS_QUERY_TABLES_H_
