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

std::optional<std::int64_t> OptionalInt(const Statement& s, int column) {
  if (s.ColumnIsNull(column)) return std::nullopt;
  return s.ColumnInt(column);
}

std::optional<double> OptionalDouble(const Statement& s, int column) {
  if (s.ColumnIsNull(column)) return std::nullopt;
  return s.ColumnDouble(column);
}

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

// An answered query (answers joined with queries and steps), filed under its participant.
Status ReadAnsweredQuery(ParticipantResults& p, const Statement& s) {
  auto role = ColumnWord(s, 3, study::ParseBlockRole);
  if (!role.ok()) return role.status();
  auto feedback = ColumnWord(s, 4, study::ParseFeedbackKind);
  if (!feedback.ok()) return feedback.status();
  auto algorithm = ColumnWord(s, 5, study::ParseAlgorithm);
  if (!algorithm.ok()) return algorithm.status();
  AnsweredQueryResult a;
  a.block_position = static_cast<int>(s.ColumnInt(1));
  a.query_index = static_cast<int>(s.ColumnInt(2));
  a.role = *role;
  a.feedback = *feedback;
  a.algorithm = *algorithm;
  a.trajectory_a = s.ColumnText(6);
  a.trajectory_b = s.ColumnText(7);
  a.level = static_cast<int>(s.ColumnInt(8));
  a.value = s.ColumnDouble(9);
  a.rt_ms = OptionalInt(s, 10);
  a.replays = OptionalInt(s, 11);
  a.slider_start = OptionalDouble(s, 12);
  a.score = OptionalDouble(s, 13);
  if (auto moved = OptionalInt(s, 14)) a.moved = *moved != 0;
  a.shown_at = s.ColumnText(15);
  a.received_at = s.ColumnText(16);
  p.answers.push_back(std::move(a));
  return Status::Ok();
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

// The store's own rows: the block order and the answered queries.
const std::vector<ParticipantRows>& StoreRowReaders() {
  static const std::vector<ParticipantRows> kRows = {
      {std::string("SELECT st.participant_id, st.block_index FROM block_assignments st") +
           kOfParticipants + "ORDER BY st.participant_id, st.position",
       ReadBlockAssignment},
      {std::string("SELECT st.participant_id, q.block_position, q.query_index, q.role, "
                   "q.feedback, q.algorithm, q.trajectory_a, q.trajectory_b, a.level, a.value, "
                   "a.rt_ms, a.replays, a.slider_start, a.query_score, a.moved, st.shown_at, "
                   "a.received_at FROM answers a JOIN queries q ON q.step_id = a.step_id "
                   "JOIN steps st ON st.id = a.step_id") +
           kOfParticipants + "ORDER BY st.participant_id, st.step_index",
       ReadAnsweredQuery},
  };
  return kRows;
}

// A step kind's table that its kind files (StepTable::file_results): its stored columns after
// the participant id, a participant's rows in the order of their steps (and rows_by).
StatusOr<ParticipantRows> StepTableRows(const StepTable& table) {
  auto names = StoredColumnList(table, "t.");
  if (!names.ok()) return names.status();
  const int count = static_cast<int>(StoredColumns(table).size());
  ParticipantRows rows;
  rows.sql = "SELECT st.participant_id" + (count > 0 ? ", " + *names : "") + " FROM " + table.name +
             " t JOIN steps st ON st.id = t.step_id" + kOfParticipants +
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
