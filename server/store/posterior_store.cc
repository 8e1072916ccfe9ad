#include "store/posterior_store.h"

#include "store/query_rows.h"

namespace scalestudy::store {

Status PosteriorStore::InsertPosteriorSnapshot(std::int64_t participant_id,
                                               const PosteriorSnapshotRow& row) {
  return db_.Run(
      "INSERT INTO posterior_snapshots (participant_id, block_position, answer_count, "
      "mean_w_json, mean_alpha, step_size, samples_json, sd_w_json, sd_alpha, mean_sigma, "
      "sd_sigma) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      participant_id, row.block_position, row.answer_count, row.mean_w_json, row.mean_alpha,
      row.step_size, row.samples_json, row.sd_w_json, row.sd_alpha, row.mean_sigma, row.sd_sigma);
}

StatusOr<std::vector<PosteriorSnapshotRow>> PosteriorStore::LoadPosteriorSnapshots(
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
