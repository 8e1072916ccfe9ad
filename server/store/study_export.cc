#include "store/study_export.h"

#include "store/participant_timing.h"

namespace scalestudy::store {
namespace {

// Runs `sql` with the study's id as its one parameter; `columns` name its result columns in order.
StatusOr<Table> Run(Database& db, const std::string& study_id, const std::string& name,
                    const std::string& sql, const std::vector<std::string>& columns) {
  auto statement = db.Query(sql, study_id);
  if (!statement.ok()) return statement.status();
  Table table{name, columns, {}};
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return table;
    std::vector<Cell> values;
    for (int c = 0; c < static_cast<int>(columns.size()); ++c) {
      switch (statement->Type(c)) {
        case ColumnType::kNull:
          values.emplace_back(std::monostate{});
          break;
        case ColumnType::kInteger:
          values.emplace_back(statement->ColumnInt(c));
          break;
        case ColumnType::kReal:
          values.emplace_back(statement->ColumnDouble(c));
          break;
        default:
          values.emplace_back(statement->ColumnText(c));
          break;
      }
    }
    table.rows.push_back(std::move(values));
  }
}

constexpr char kCompleted[] = "(CASE WHEN p.status = 'completed' THEN 1 ELSE 0 END)";

// Who a row of the answers and participants tables belongs to: the participant's id, study,
// label, recruitment ids and between-subject condition (empty without conditions), first in both
// (SQL over participants aliased p, and the column names).
constexpr char kParticipantIdsSql[] =
    "p.id, p.study_id, p.label, p.prolific_pid, p.prolific_study_id, p.prolific_session_id, "
    "p.mturk_worker_id, p.mturk_assignment_id, p.condition_id, ";
std::vector<std::string> WithParticipantIds(std::initializer_list<std::string> columns) {
  std::vector<std::string> out = {"participant",
                                  "study",
                                  "label",
                                  "prolific_pid",
                                  "prolific_study_id",
                                  "prolific_session_id",
                                  "mturk_worker_id",
                                  "mturk_assignment_id",
                                  "condition"};
  out.insert(out.end(), columns);
  return out;
}

}  // namespace

StatusOr<Table> ExportAnswers(Database& db, const std::string& study_id) {
  const SqlDialect& sql = db.sql();
  return Run(db, study_id, "answers",
             std::string("SELECT ") + kParticipantIdsSql + kCompleted + ", q.block_position, " +
                 sql.JsonText("s.payload_json", "query.block.id") +
                 ", q.role, q.feedback, q.epsilon, q.algorithm, q.query_index, q.trajectory_a, "
                 "q.trajectory_b, a.value, a.level, a.rt_ms, a.slider_start, a.moved, a.replays, "
                 "a.meta_json, " +
                 sql.JsonNumber("a.meta_json", "reloads") + ", s.shown_at, a.received_at, " +
                 ServerMsSql(sql, "a") +
                 ", a.posterior_mean_w_json, a.posterior_mean_alpha, a.posterior_mean_sigma, "
                 "a.acceptance_rate, a.query_score, p.preview, p.protocol_version FROM answers a "
                 "JOIN queries q ON "
                 "q.step_id = a.step_id "
                 "JOIN steps s ON s.id = a.step_id JOIN participants p ON p.id = s.participant_id "
                 "WHERE p.study_id = ? ORDER BY p.id, s.step_index",
             WithParticipantIds({"completed",
                                 "block_position",
                                 "block",
                                 "role",
                                 "feedback",
                                 "epsilon",
                                 "algorithm",
                                 "query_index",
                                 "trajectory_a",
                                 "trajectory_b",
                                 "response",
                                 "level",
                                 "rt_ms",
                                 "slider_start",
                                 "moved",
                                 "replays",
                                 "meta",
                                 "reloads",
                                 "shown_at",
                                 "answered_at",
                                 "server_ms",
                                 "posterior_mean_w",
                                 "posterior_mean_alpha",
                                 "posterior_mean_sigma",
                                 "acceptance_rate",
                                 "query_score",
                                 "preview",
                                 "protocol_version"}));
}

StatusOr<Table> ExportParticipants(Database& db, const std::string& study_id) {
  const SqlDialect& sql = db.sql();
  return Run(
      db, study_id, "participants",
      std::string("SELECT ") + kParticipantIdsSql + "p.status, " + kCompleted +
          ", p.counterbalance_slot, (SELECT " + sql.GroupConcat("block_index", "' '", "position") +
          " FROM (SELECT block_index, position FROM block_assignments b WHERE "
          "b.participant_id = p.id ORDER BY position) AS blocks), p.current_step, "
          "p.consent_version, p.consent_given, p.consent_at, "
          "p.created_at, p.last_seen_at, p.completed_at, (SELECT COUNT(*) FROM answers a "
          "JOIN steps s ON s.id = a.step_id WHERE s.participant_id = p.id), p.user_agent, "
          "(SELECT COUNT(*) FROM attention_checks c JOIN steps s ON s.id = c.step_id "
          "WHERE s.participant_id = p.id AND c.passed = 1), (SELECT COUNT(*) FROM "
          "attention_checks c JOIN steps s ON s.id = c.step_id WHERE s.participant_id = "
          "p.id AND c.passed = 0), " +
          SecondsToCompleteSql(sql) + ", " + BlockSecondsSql(sql) +
          ", p.preview, p.protocol_version FROM participants p WHERE p.study_id = ? ORDER BY p.id",
      WithParticipantIds({"status", "completed", "counterbalance_slot", "block_order",
                          "current_step", "consent_version", "consent_given", "consent_at",
                          "created_at", "last_seen_at", "completed_at", "answers", "user_agent",
                          "attention_checks_passed", "attention_checks_failed",
                          "seconds_to_complete", "block_seconds", "preview", "protocol_version"}));
}

StatusOr<Table> ExportRatings(Database& db, const std::string& study_id) {
  return Run(db, study_id, "ratings",
             std::string("SELECT p.id, p.prolific_pid, p.condition_id, ") + kCompleted +
                 ", r.block_position, " + db.sql().JsonText("s.payload_json", "rating.block.id") +
                 ", r.trajectory, r.rating, s.shown_at, r.received_at, p.preview, "
                 "p.protocol_version FROM ratings r "
                 "JOIN steps s ON "
                 "s.id = r.step_id JOIN participants p ON p.id = s.participant_id "
                 "WHERE p.study_id = ? ORDER BY p.id, s.step_index",
             {"participant", "prolific_pid", "condition", "completed", "block_position", "block",
              "trajectory", "rating", "shown_at", "answered_at", "preview", "protocol_version"});
}

StatusOr<Table> ExportSurveys(Database& db, const std::string& study_id) {
  return Run(db, study_id, "surveys",
             std::string("SELECT p.id, p.prolific_pid, p.condition_id, ") + kCompleted +
                 ", v.kind, v.response_json, v.received_at, p.preview, p.protocol_version FROM "
                 "surveys v JOIN steps s "
                 "ON s.id = "
                 "v.step_id JOIN participants p ON p.id = s.participant_id "
                 "WHERE p.study_id = ? ORDER BY p.id, s.step_index",
             {"participant", "prolific_pid", "condition", "completed", "kind", "response",
              "answered_at", "preview", "protocol_version"});
}

StatusOr<Table> ExportQuizAttempts(Database& db, const std::string& study_id) {
  return Run(db, study_id, "quiz_attempts",
             std::string("SELECT p.id, p.prolific_pid, p.condition_id, ") + kCompleted +
                 ", a.attempt, a.correct, a.response_json, a.received_at, p.preview, "
                 "p.protocol_version FROM quiz_attempts a "
                 "JOIN steps s ON s.id = a.step_id JOIN participants p ON p.id = s.participant_id "
                 "WHERE p.study_id = ? ORDER BY p.id, a.attempt",
             {"participant", "prolific_pid", "condition", "completed", "attempt", "correct",
              "response", "answered_at", "preview", "protocol_version"});
}

StatusOr<Table> ExportAttentionChecks(Database& db, const std::string& study_id) {
  return Run(db, study_id, "attention_checks",
             std::string("SELECT p.id, p.prolific_pid, p.condition_id, ") + kCompleted +
                 ", c.block_position, " + db.sql().JsonText("s.payload_json", "query.block.id") +
                 ", c.check_index, c.trajectory_a, c.trajectory_b, c.expect, c.value, c.level, "
                 "c.passed, c.rt_ms, c.meta_json, s.shown_at, c.received_at, " +
                 ServerMsSql(db.sql(), "c") +
                 ", p.preview, p.protocol_version FROM attention_checks c JOIN steps s ON s.id = "
                 "c.step_id "
                 "JOIN participants p ON p.id = s.participant_id WHERE p.study_id = ? "
                 "ORDER BY p.id, s.step_index",
             {"participant", "prolific_pid", "condition",    "completed",    "block_position",
              "block",       "check_index",  "trajectory_a", "trajectory_b", "expect",
              "response",    "level",        "passed",       "rt_ms",        "meta",
              "shown_at",    "answered_at",  "server_ms",    "preview",      "protocol_version"});
}

StatusOr<Table> ExportClientEvents(Database& db, const std::string& study_id) {
  return Run(db, study_id, "client_events",
             std::string("SELECT p.id, p.prolific_pid, p.condition_id, ") + kCompleted +
                 ", s.step_index, s.kind, e.kind, e.payload_json, " +
                 db.sql().TimeOfEpochMs("e.client_time_ms") +
                 ", e.client_time_ms, e.received_at, e.tab, e.seq, p.preview, p.protocol_version "
                 "FROM client_events e JOIN "
                 "participants p ON p.id = "
                 "e.participant_id LEFT JOIN steps s ON s.id = e.step_id WHERE p.study_id = ? "
                 "ORDER BY p.id, e.id",
             {"participant", "prolific_pid", "condition", "completed", "step_index", "step_kind",
              "kind", "payload", "client_time", "client_time_ms", "received_at", "tab", "seq",
              "preview", "protocol_version"});
}

StatusOr<Table> ExportStudy(Database& db, const std::string& study_id) {
  return Run(db, study_id, "study",
             "SELECT id, title, protocol_sha256, COALESCE(" +
                 db.sql().JsonText("protocol_json", "trajectories.normalize") +
                 ", 'none'), created_at, (SELECT COUNT(*) FROM participants p WHERE p.study_id = "
                 "studies.id), protocol_version FROM studies WHERE id = ?",
             {"study", "title", "protocol_sha256", "feature_normalization", "created_at",
              "participants", "protocol_version"});
}

StatusOr<Table> ExportProtocolVersions(Database& db, const std::string& study_id) {
  return Run(db, study_id, "protocol_versions",
             "SELECT v.study_id, v.version, v.protocol_sha256, v.created_at, (SELECT COUNT(*) "
             "FROM participants p WHERE p.study_id = v.study_id AND p.protocol_version = "
             "v.version AND p.preview = 0), (SELECT COUNT(*) FROM participants p WHERE "
             "p.study_id = v.study_id AND p.protocol_version = v.version AND p.preview = 1), "
             "v.protocol_json FROM protocol_versions v WHERE v.study_id = ? ORDER BY v.version",
             {"study", "protocol_version", "protocol_sha256", "created_at", "participants",
              "previews", "protocol"});
}

StatusOr<std::vector<Table>> ExportAll(Database& db, const std::string& study_id) {
  std::vector<Table> tables;
  for (auto export_table :
       {ExportAnswers, ExportParticipants, ExportRatings, ExportSurveys, ExportQuizAttempts,
        ExportAttentionChecks, ExportClientEvents, ExportProtocolVersions, ExportStudy}) {
    auto table = export_table(db, study_id);
    if (!table.ok()) return table.status();
    tables.push_back(std::move(table).value());
  }
  return tables;
}

StatusOr<std::vector<std::string>> StudyIds(Database& db) {
  auto statement = db.Prepare("SELECT id FROM studies ORDER BY id");
  if (!statement.ok()) return statement.status();
  std::vector<std::string> ids;
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return ids;
    ids.push_back(statement->ColumnText(0));
  }
}

}  // namespace scalestudy::store
