#include "store/response_store.h"

#include "store/query_rows.h"

namespace scalestudy::store {

Status ResponseStore::InsertQuery(std::int64_t step_id, const QueryRow& q) {
  return db_.Run(
      "INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, "
      "algorithm, trajectory_a, trajectory_b, score) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      step_id, q.block_position, q.query_index, study::ToString(q.role),
      study::ToString(q.feedback), q.epsilon, study::ToString(q.algorithm), q.trajectory_a,
      q.trajectory_b, q.score);
}

StatusOr<QueryRow> ResponseStore::LoadQuery(std::int64_t step_id) {
  auto row = QueryOne<QueryRow>(
      db_.Query("SELECT block_position, query_index, role, feedback, epsilon, algorithm, "
                "trajectory_a, trajectory_b, score FROM queries WHERE step_id = ?",
                step_id),
      [](const Statement& s) -> StatusOr<QueryRow> {
        auto role = ColumnWord(s, 2, study::ParseBlockRole);
        if (!role.ok()) return role.status();
        auto feedback = ColumnWord(s, 3, study::ParseFeedbackKind);
        if (!feedback.ok()) return feedback.status();
        auto algorithm = ColumnWord(s, 5, study::ParseAlgorithm);
        if (!algorithm.ok()) return algorithm.status();
        return QueryRow{static_cast<int>(s.ColumnInt(0)),
                        static_cast<int>(s.ColumnInt(1)),
                        *role,
                        *feedback,
                        s.ColumnDouble(4),
                        *algorithm,
                        s.ColumnText(6),
                        s.ColumnText(7),
                        s.ColumnDouble(8)};
      });
  if (!row.ok()) return row.status();
  if (!row->has_value()) return Status::Error("no query for step " + std::to_string(step_id));
  return **row;
}

Status ResponseStore::InsertAnswer(std::int64_t step_id, const AnswerRow& a) {
  return db_.Run(
      "INSERT INTO answers (step_id, level, value, rt_ms, slider_start, moved, replays, "
      "meta_json, posterior_mean_w_json, posterior_mean_alpha, acceptance_rate, query_score, "
      "posterior_mean_sigma) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      step_id, a.level, a.value, a.rt_ms, a.slider_start, a.moved, a.replays, a.meta_json,
      a.posterior_mean_w_json, a.posterior_mean_alpha, a.acceptance_rate, a.query_score,
      a.posterior_mean_sigma);
}

StatusOr<std::vector<AnsweredQuery>> ResponseStore::LoadLearningAnswers(
    std::int64_t participant_id) {
  return QueryAll<AnsweredQuery>(
      db_.Query("SELECT q.block_position, q.query_index, q.trajectory_a, q.trajectory_b, a.level "
                "FROM queries q JOIN answers a ON a.step_id = q.step_id "
                "JOIN steps s ON s.id = q.step_id "
                "WHERE s.participant_id = ? AND q.role = 'learning' "
                "ORDER BY q.block_position, q.query_index",
                participant_id),
      [](const Statement& s) {
        return AnsweredQuery{static_cast<int>(s.ColumnInt(0)), static_cast<int>(s.ColumnInt(1)),
                             s.ColumnText(2), s.ColumnText(3), static_cast<int>(s.ColumnInt(4))};
      });
}

Status ResponseStore::InsertPosteriorSnapshot(std::int64_t participant_id,
                                              const PosteriorSnapshotRow& row) {
  return db_.Run(
      "INSERT INTO posterior_snapshots (participant_id, block_position, answer_count, "
      "mean_w_json, mean_alpha, step_size, samples_json, sd_w_json, sd_alpha, mean_sigma, "
      "sd_sigma) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      participant_id, row.block_position, row.answer_count, row.mean_w_json, row.mean_alpha,
      row.step_size, row.samples_json, row.sd_w_json, row.sd_alpha, row.mean_sigma, row.sd_sigma);
}

StatusOr<std::vector<PosteriorSnapshotRow>> ResponseStore::LoadPosteriorSnapshots(
    std::int64_t participant_id) {
  return QueryAll<PosteriorSnapshotRow>(
      db_.Query("SELECT block_position, answer_count, mean_w_json, COALESCE(sd_w_json, '[]'), "
                "mean_alpha, COALESCE(sd_alpha, 0), step_size, samples_json, mean_sigma, "
                "sd_sigma FROM posterior_snapshots WHERE participant_id = ? "
                "ORDER BY block_position, answer_count",
                participant_id),
      [](const Statement& s) {
        PosteriorSnapshotRow row{static_cast<int>(s.ColumnInt(0)),
                                 static_cast<int>(s.ColumnInt(1)),
                                 s.ColumnText(2),
                                 s.ColumnText(3),
                                 s.ColumnDouble(4),
                                 s.ColumnDouble(5),
                                 s.ColumnDouble(6),
                                 std::nullopt,
                                 std::nullopt,
                                 std::nullopt};
        if (!s.ColumnIsNull(7)) row.samples_json = s.ColumnText(7);
        if (!s.ColumnIsNull(8)) row.mean_sigma = s.ColumnDouble(8);
        if (!s.ColumnIsNull(9)) row.sd_sigma = s.ColumnDouble(9);
        return row;
      });
}

}  // namespace scalestudy::store
