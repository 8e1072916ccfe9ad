#include "store/study_results.h"

#include <functional>
#include <sstream>
#include <string>
#include <unordered_map>

#include "store/participant_timing.h"
#include "store/query_rows.h"
#include "store/step_table.h"

namespace scalestudy::store {
namespace {

// Every query selects the participant id first and filters by ?1 = study and ?2 = participant
// (NULL: all).
constexpr char kOfParticipants[] =
    " JOIN participants p ON p.id = st.participant_id WHERE p.study_id = ?1 "
    "AND (CAST(?2 AS BIGINT) IS NULL OR p.id = ?2) ";

// A row of LoadParticipantResults' participant query (the columns in its order).
StatusOr<ParticipantResults> ReadParticipantResults(const Statement& s) {
  auto status = ColumnWord(s, 3, study::ParseParticipantStatus);
  if (!status.ok()) return status.status();
  ParticipantResults p;
  p.id = s.ColumnInt(0);
  p.label = OptionalText(s, 1);
  p.prolific_pid = OptionalText(s, 2);
  p.status = *status;
  p.current_step = static_cast<int>(s.ColumnInt(4));
  if (!s.ColumnText(5).empty()) {
    auto kind = ColumnWord(s, 5, study::ParseStepKind);
    if (!kind.ok()) return kind.status();
    p.current_kind = *kind;
  }
  p.seed = static_cast<std::uint64_t>(s.ColumnInt(6));
  p.counterbalance_slot = s.ColumnInt(7);
  p.created_at = s.ColumnText(8);
  p.last_seen_at = s.ColumnText(9);
  p.completed_at = OptionalText(s, 10);
  p.idle_seconds = s.ColumnInt(11);
  if (!s.ColumnIsNull(12)) p.seconds_to_complete = s.ColumnDouble(12);
  p.condition = OptionalText(s, 14);
  p.preview = s.ColumnInt(15) != 0;
  p.protocol_version = static_cast<int>(s.ColumnInt(16));
  std::istringstream blocks(s.ColumnText(13));
  for (double seconds; blocks >> seconds;) p.block_seconds.push_back(seconds);
  return p;
}

Status ReadBlockAssignment(ParticipantResults& p, const Statement& s) {
  p.block_order.push_back(static_cast<int>(s.ColumnInt(1)));
  return Status::Ok();
}

// What is filed into each participant after the participants themselves: the (participant id,
// ...) rows of each statement, each row filed by its reader.
struct ParticipantRows {
  std::string sql;
  std::function<Status(ParticipantResults&, const Statement&)> read;
};

// The store's own rows: the block order.
const std::vector<ParticipantRows>& StoreRowReaders() {
  static const std::vector<ParticipantRows> kRows = {
      {std::string("SELECT st.participant_id, st.block_index FROM block_assignments st") +
           kOfParticipants + "ORDER BY st.participant_id, st.position",
       ReadBlockAssignment},
  };
  return kRows;
}

// A step kind's table that its kind files (StepTable::file_results): its ResultColumns after the
// participant id, a participant's rows in the order of their steps (and rows_by).
StatusOr<ParticipantRows> StepTableRows(const StepTable& table) {
  auto sql = ResultRowsSqlOf(table);
  if (!sql.ok()) return sql.status();
  const int count = static_cast<int>(ResultColumns(table).size());
  ParticipantRows rows;
  rows.sql = "SELECT st.participant_id, " + sql->columns + " FROM " + sql->from + kOfParticipants +
             "ORDER BY st.participant_id, st.step_index" +
             (table.rows_by.empty() ? "" : ", t." + table.rows_by);
  rows.read = [&table, count](ParticipantResults& p, const Statement& s) {
    std::vector<Cell> row = RowCells(s, count + 1);
    row.erase(row.begin());  // the participant id
    return table.file_results(p, row);
  };
  return rows;
}

// Runs `rows.sql` and files each row into its participant of `by_id` (rows of others are skipped).
Status FileRows(Database& db, const ParticipantRows& rows, const std::string& study_id,
                std::optional<std::int64_t> participant_id,
                const std::unordered_map<std::int64_t, ParticipantResults*>& by_id) {
  auto statement = db.Query(rows.sql, study_id, participant_id);
  if (!statement.ok()) return statement.status();
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
    if (auto it = by_id.find(statement->ColumnInt(0)); it != by_id.end())
      if (Status s = rows.read(*it->second, *statement); !s.ok()) return s;
  }
}

}  // namespace

StatusOr<std::vector<ParticipantResults>> LoadParticipantResults(
    Database& db, const std::string& study_id, const StepKinds& kinds,
    std::optional<std::int64_t> participant_id) {
  auto participants = QueryAll<ParticipantResults>(
      db.Query(
          "SELECT p.id, p.label, p.prolific_pid, p.status, p.current_step, "
          "COALESCE((SELECT kind FROM steps s WHERE s.participant_id = p.id "
          "AND s.step_index = p.current_step), ''), p.seed, p.counterbalance_slot, "
          "p.created_at, p.last_seen_at, p.completed_at, (" +
              db.sql().MillisecondsBetween("p.last_seen_at", db.sql().Now()) + ") / 1000, " +
              SecondsToCompleteSql(db.sql()) + ", " +
              BlockSecondsSql(db.sql(), kinds.block_questions) +
              ", p.condition_id, p.preview, p.protocol_version FROM participants p "
              "WHERE p.study_id = ?1 AND (CAST(?2 AS BIGINT) IS NULL OR p.id = ?2) ORDER BY p.id",
          study_id, participant_id),
      ReadParticipantResults);
  if (!participants.ok()) return participants.status();
  std::unordered_map<std::int64_t, ParticipantResults*> by_id;
  for (auto& p : *participants) by_id[p.id] = &p;
  for (const ParticipantRows& rows : StoreRowReaders())
    if (Status s = FileRows(db, rows, study_id, participant_id, by_id); !s.ok()) return s;
  for (const StepTable* table : kinds.tables) {
    if (!table->file_results) continue;
    auto rows = StepTableRows(*table);
    if (!rows.ok()) return rows.status();
    if (Status s = FileRows(db, *rows, study_id, participant_id, by_id); !s.ok()) return s;
  }
  return participants;
}

StatusOr<std::vector<std::pair<study::DeletionReason, std::int64_t>>> DeletionCounts(
    Database& db, const std::string& study_id) {
  using Count = std::pair<study::DeletionReason, std::int64_t>;
  return QueryAll<Count>(
      db.Query("SELECT reason, COUNT(*) FROM deletions WHERE study_id = ? GROUP BY reason "
               "ORDER BY reason",
               study_id),
      [](const Statement& s) -> StatusOr<Count> {
        auto reason = ColumnWord(s, 0, study::ParseDeletionReason);
        if (!reason.ok()) return reason.status();
        return Count{*reason, s.ColumnInt(1)};
      });
}

}  // namespace scalestudy::store
