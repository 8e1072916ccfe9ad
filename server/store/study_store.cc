#include "store/study_store.h"

#include "store/query_rows.h"

namespace scalestudy::store {
namespace {

StatusOr<std::int64_t> QueryInt(StatusOr<Statement> statement) {
  auto value = QueryOne<std::int64_t>(std::move(statement),
                                      [](const Statement& s) { return s.ColumnInt(0); });
  if (!value.ok()) return value.status();
  return value->value_or(0);
}

constexpr char kParticipantColumns[] =
    "SELECT id, study_id, token_nonce, seed, counterbalance_slot, status, current_step, "
    "prolific_pid, prolific_study_id, prolific_session_id, label, condition_id FROM participants ";

StatusOr<ParticipantRow> ReadParticipant(const Statement& s) {
  auto status = ColumnWord(s, 5, study::ParseParticipantStatus);
  if (!status.ok()) return status.status();
  ParticipantRow p;
  p.id = s.ColumnInt(0);
  p.study_id = s.ColumnText(1);
  p.token_nonce = s.ColumnText(2);
  p.seed = static_cast<std::uint64_t>(s.ColumnInt(3));
  p.counterbalance_slot = s.ColumnInt(4);
  p.status = *status;
  p.current_step = static_cast<int>(s.ColumnInt(6));
  p.prolific_pid = OptionalText(s, 7);
  p.prolific_study_id = OptionalText(s, 8);
  p.prolific_session_id = OptionalText(s, 9);
  p.label = OptionalText(s, 10);
  p.condition = OptionalText(s, 11);
  return p;
}

}  // namespace

Status StudyStore::EnsureStudy(const std::string& id, const std::string& title,
                               const std::string& protocol_json, const std::string& protocol_sha256,
                               bool open) {
  auto stored =
      QueryOne<std::string>(db_.Query("SELECT protocol_sha256 FROM studies WHERE id = ?", id),
                            [](const Statement& s) { return s.ColumnText(0); });
  if (!stored.ok()) return stored.status();
  if (!stored->has_value()) {
    return db_.Run(
        "INSERT INTO studies (id, title, protocol_json, protocol_sha256, is_open) "
        "VALUES (?, ?, ?, ?, ?)",
        id, title, protocol_json, protocol_sha256, open);
  }
  if (**stored == protocol_sha256) return Status::Ok();
  auto participants =
      QueryInt(db_.Query("SELECT COUNT(*) FROM participants WHERE study_id = ?", id));
  if (!participants.ok()) return participants.status();
  if (*participants > 0) {
    return Status::Error("study '" + id + "' already has " + std::to_string(*participants) +
                         " participants under a different protocol; give the changed protocol "
                         "a new study id (their step plans depend on the protocol)");
  }
  return db_.Run(
      "UPDATE studies SET title = ?, protocol_json = ?, protocol_sha256 = ?, is_open = ? "
      "WHERE id = ?",
      title, protocol_json, protocol_sha256, open, id);
}

StatusOr<std::optional<std::string>> StudyStore::StoredProtocolSha256(const std::string& study_id) {
  return QueryOne<std::string>(
      db_.Query("SELECT protocol_sha256 FROM studies WHERE id = ?", study_id),
      [](const Statement& s) { return s.ColumnText(0); });
}

StatusOr<bool> StudyStore::IsOpen(const std::string& study_id) {
  auto open = QueryInt(db_.Query("SELECT is_open FROM studies WHERE id = ?", study_id));
  if (!open.ok()) return open.status();
  return *open == 1;
}

Status StudyStore::SetOpen(const std::string& study_id, bool open) {
  return db_.Run("UPDATE studies SET is_open = ? WHERE id = ?", open, study_id);
}

StatusOr<StudyCounts> StudyStore::Counts(const std::string& study_id) {
  auto row = QueryOne<StudyCounts>(
      db_.Query("SELECT COUNT(*), COALESCE(SUM(status = 'completed'), 0), "
                "(SELECT COUNT(*) FROM answers a JOIN steps s ON s.id = a.step_id "
                " JOIN participants q ON q.id = s.participant_id WHERE q.study_id = ?1) "
                "FROM participants WHERE study_id = ?1",
                study_id),
      [](const Statement& s) {
        return StudyCounts{s.ColumnInt(0), s.ColumnInt(1), s.ColumnInt(2)};
      });
  if (!row.ok()) return row.status();
  return row->value_or(StudyCounts{});
}

StatusOr<std::int64_t> StudyStore::ActiveParticipants(const std::string& study_id) {
  return QueryInt(db_.Query(
      "SELECT COUNT(*) FROM participants WHERE study_id = ? AND status != 'withdrawn'", study_id));
}

StatusOr<std::int64_t> StudyStore::NextCounterbalanceSlot(const std::string& study_id) {
  return QueryInt(db_.Query(
      "SELECT COALESCE(MAX(counterbalance_slot) + 1, 0) FROM participants WHERE study_id = ?",
      study_id));
}

StatusOr<std::optional<std::pair<std::string, std::string>>> StudyStore::AnyParticipantToken(
    const std::string& study_id) {
  return QueryOne<std::pair<std::string, std::string>>(
      db_.Query("SELECT token_nonce, token_sha256 FROM participants WHERE study_id = ? "
                "ORDER BY id LIMIT 1",
                study_id),
      [](const Statement& s) { return std::make_pair(s.ColumnText(0), s.ColumnText(1)); });
}

StatusOr<std::int64_t> StudyStore::InsertParticipant(const NewParticipant& p) {
  Status s = db_.Run(
      "INSERT INTO participants (study_id, token_sha256, token_nonce, seed, counterbalance_slot, "
      "label, prolific_pid, prolific_study_id, prolific_session_id, mturk_worker_id, "
      "mturk_assignment_id, user_agent, client_request_sha256, condition_id) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      p.study_id, p.token_sha256, p.token_nonce, static_cast<std::int64_t>(p.seed),
      p.counterbalance_slot, p.label, p.prolific_pid, p.prolific_study_id, p.prolific_session_id,
      p.mturk_worker_id, p.mturk_assignment_id, p.user_agent, p.client_request_sha256, p.condition);
  if (!s.ok()) return s;
  return db_.LastInsertRowId();
}

StatusOr<std::optional<ParticipantRow>> StudyStore::FindParticipantByTokenHash(
    const std::string& sha256) {
  return QueryOne<ParticipantRow>(
      db_.Query(std::string(kParticipantColumns) + "WHERE token_sha256 = ?", sha256),
      ReadParticipant);
}

StatusOr<std::optional<ParticipantRow>> StudyStore::FindParticipantByProlificId(
    const std::string& study_id, const std::string& pid) {
  return QueryOne<ParticipantRow>(
      db_.Query(std::string(kParticipantColumns) + "WHERE study_id = ? AND prolific_pid = ?",
                study_id, pid),
      ReadParticipant);
}

StatusOr<std::optional<ParticipantRow>> StudyStore::FindParticipantByClientRequest(
    const std::string& study_id, const std::string& sha256) {
  return QueryOne<ParticipantRow>(db_.Query(std::string(kParticipantColumns) +
                                                "WHERE study_id = ? AND client_request_sha256 = ?",
                                            study_id, sha256),
                                  ReadParticipant);
}

Status StudyStore::UpdateProgress(std::int64_t participant_id, int current_step,
                                  study::ParticipantStatus status) {
  return db_.Run(
      "UPDATE participants SET current_step = ?1, status = ?2, "
      "last_seen_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), "
      "completed_at = CASE WHEN ?2 = 'completed' THEN strftime('%Y-%m-%dT%H:%M:%fZ', 'now') "
      "ELSE completed_at END WHERE id = ?3",
      current_step, study::ToString(status), participant_id);
}

Status StudyStore::RecordConsent(std::int64_t participant_id, const std::string& version,
                                 bool given) {
  return db_.Run(
      "UPDATE participants SET consent_version = ?, consent_given = ?, "
      "consent_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?",
      version, given, participant_id);
}

Status StudyStore::InsertBlockOrder(std::int64_t participant_id, const std::vector<int>& order) {
  for (int position = 0; position < static_cast<int>(order.size()); ++position) {
    Status s = db_.Run(
        "INSERT INTO block_assignments (participant_id, position, block_index) VALUES (?, ?, ?)",
        participant_id, position, order[position]);
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

StatusOr<std::vector<int>> StudyStore::LoadBlockOrder(std::int64_t participant_id) {
  return QueryAll<int>(
      db_.Query("SELECT block_index FROM block_assignments WHERE participant_id = ? "
                "ORDER BY position",
                participant_id),
      [](const Statement& s) { return static_cast<int>(s.ColumnInt(0)); });
}

StatusOr<std::int64_t> StudyStore::InsertStep(std::int64_t participant_id, const StepRow& step) {
  const std::optional<std::string> shown_at =
      step.shown_at.empty() ? std::nullopt : std::optional(step.shown_at);
  Status s = db_.Run(
      "INSERT INTO steps (participant_id, step_index, public_id, kind, block_position, "
      "payload_json, shown_at) VALUES (?, ?, ?, ?, ?, ?, "
      "coalesce(?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now')))",
      participant_id, step.index, step.public_id, study::ToString(step.kind), step.block_position,
      step.payload_json, shown_at);
  if (!s.ok()) return s;
  return db_.LastInsertRowId();
}

StatusOr<std::vector<StepRow>> StudyStore::LoadSteps(std::int64_t participant_id) {
  return QueryAll<StepRow>(
      db_.Query("SELECT id, step_index, public_id, kind, block_position, payload_json, "
                "request_sha256, response_json, shown_at FROM steps WHERE participant_id = ? "
                "ORDER BY step_index",
                participant_id),
      [](const Statement& s) -> StatusOr<StepRow> {
        auto kind = ColumnWord(s, 3, study::ParseStepKind);
        if (!kind.ok()) return kind.status();
        StepRow row;
        row.id = s.ColumnInt(0);
        row.index = static_cast<int>(s.ColumnInt(1));
        row.public_id = s.ColumnText(2);
        row.kind = *kind;
        if (!s.ColumnIsNull(4)) row.block_position = static_cast<int>(s.ColumnInt(4));
        row.payload_json = s.ColumnText(5);
        row.request_sha256 = OptionalText(s, 6);
        row.response_json = OptionalText(s, 7);
        row.shown_at = s.ColumnText(8);
        return row;
      });
}

Status StudyStore::MarkStepAnswered(std::int64_t step_id, const std::string& request_sha256,
                                    const std::string& response_json) {
  Status s = db_.Run(
      "UPDATE steps SET request_sha256 = ?, response_json = ?, "
      "answered_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') "
      "WHERE id = ? AND request_sha256 IS NULL",
      request_sha256, response_json, step_id);
  if (!s.ok()) return s;
  if (db_.Changes() != 1)
    return Status::Error("step " + std::to_string(step_id) + " was already answered");
  return Status::Ok();
}

Status StudyStore::InsertQuery(std::int64_t step_id, const QueryRow& q) {
  return db_.Run(
      "INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, "
      "algorithm, trajectory_a, trajectory_b, score) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      step_id, q.block_position, q.query_index, study::ToString(q.role),
      study::ToString(q.feedback), q.epsilon, study::ToString(q.algorithm), q.trajectory_a,
      q.trajectory_b, q.score);
}

StatusOr<QueryRow> StudyStore::LoadQuery(std::int64_t step_id) {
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

Status StudyStore::InsertAnswer(std::int64_t step_id, const AnswerRow& a) {
  return db_.Run(
      "INSERT INTO answers (step_id, level, value, rt_ms, slider_start, moved, replays, "
      "meta_json, posterior_mean_w_json, posterior_mean_alpha, acceptance_rate, query_score, "
      "posterior_mean_sigma) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      step_id, a.level, a.value, a.rt_ms, a.slider_start, a.moved, a.replays, a.meta_json,
      a.posterior_mean_w_json, a.posterior_mean_alpha, a.acceptance_rate, a.query_score,
      a.posterior_mean_sigma);
}

StatusOr<std::vector<AnsweredQuery>> StudyStore::LoadLearningAnswers(std::int64_t participant_id) {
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

Status StudyStore::InsertRating(std::int64_t step_id, int block_position,
                                const std::string& trajectory, int rating) {
  return db_.Run(
      "INSERT INTO ratings (step_id, block_position, trajectory, rating) VALUES (?, ?, ?, ?)",
      step_id, block_position, trajectory, rating);
}

Status StudyStore::InsertSurvey(std::int64_t step_id, study::StepKind kind,
                                const std::string& response_json) {
  return db_.Run("INSERT INTO surveys (step_id, kind, response_json) VALUES (?, ?, ?)", step_id,
                 study::ToString(kind), response_json);
}

Status StudyStore::InsertAttentionCheck(std::int64_t step_id, const AttentionCheckRow& c) {
  return db_.Run(
      "INSERT INTO attention_checks (step_id, block_position, check_index, trajectory_a, "
      "trajectory_b, expect, level, value, passed, rt_ms, meta_json) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      step_id, c.block_position, c.check_index, c.trajectory_a, c.trajectory_b,
      study::ToString(c.expect), c.level, c.value, c.passed, c.rt_ms, c.meta_json);
}

Status StudyStore::InsertQuizAttempt(std::int64_t step_id, const QuizAttemptRow& a) {
  return db_.Run(
      "INSERT INTO quiz_attempts (step_id, attempt, response_json, correct, request_sha256) "
      "VALUES (?, ?, ?, ?, ?)",
      step_id, a.attempt, a.response_json, a.correct, a.request_sha256);
}

StatusOr<bool> StudyStore::InsertClientEvent(std::int64_t participant_id, const ClientEventRow& e) {
  if (Status s = db_.Run(
          "INSERT OR IGNORE INTO client_events (participant_id, step_id, kind, payload_json, "
          "client_time_ms, tab, seq) VALUES (?1, (SELECT id FROM steps WHERE participant_id = ?1 "
          "AND public_id = ?2), ?3, ?4, ?5, ?6, ?7)",
          participant_id, e.step_public_id, study::ToString(e.kind), e.detail_json,
          e.client_time_ms, e.tab, e.seq);
      !s.ok())
    return s;
  return db_.Changes() == 1;
}

StatusOr<std::int64_t> StudyStore::CountClientEvents(std::int64_t participant_id) {
  return QueryInt(
      db_.Query("SELECT COUNT(*) FROM client_events WHERE participant_id = ?", participant_id));
}

StatusOr<std::vector<QuizAttemptRow>> StudyStore::LoadQuizAttempts(std::int64_t step_id) {
  return QueryAll<QuizAttemptRow>(
      db_.Query("SELECT attempt, request_sha256, response_json, correct FROM quiz_attempts "
                "WHERE step_id = ? ORDER BY attempt",
                step_id),
      [](const Statement& s) {
        return QuizAttemptRow{static_cast<int>(s.ColumnInt(0)), s.ColumnText(1), s.ColumnText(2),
                              s.ColumnInt(3) == 1};
      });
}

StatusOr<bool> StudyStore::DeleteParticipant(const std::string& study_id,
                                             std::int64_t participant_id,
                                             study::DeletionReason reason) {
  if (Status s = db_.Run("DELETE FROM participants WHERE id = ? AND study_id = ?", participant_id,
                         study_id);
      !s.ok())
    return s;
  if (db_.Changes() == 0) return false;
  if (Status s = db_.Run("INSERT INTO deletions (study_id, reason) VALUES (?, ?)", study_id,
                         study::ToString(reason));
      !s.ok())
    return s;
  return true;
}

StatusOr<std::optional<std::string>> StudyStore::AdminTokenHash() {
  return QueryOne<std::string>(
      db_.Query("SELECT token_sha256 FROM admin_tokens ORDER BY id DESC LIMIT 1"),
      [](const Statement& s) { return s.ColumnText(0); });
}

Status StudyStore::InsertAdminToken(const std::string& sha256) {
  return db_.Run("INSERT INTO admin_tokens (token_sha256) VALUES (?)", sha256);
}

Status StudyStore::InsertAdminSession(const std::string& sha256, const std::string& created_at,
                                      const std::string& expires_at) {
  return db_.Run("INSERT INTO admin_sessions (id_sha256, created_at, expires_at) VALUES (?, ?, ?)",
                 sha256, created_at, expires_at);
}

StatusOr<bool> StudyStore::AdminSessionValid(const std::string& sha256, const std::string& now) {
  auto found = QueryOne<std::int64_t>(
      db_.Query("SELECT 1 FROM admin_sessions WHERE id_sha256 = ? AND revoked_at IS NULL AND "
                "expires_at > ?",
                sha256, now),
      [](const Statement& s) { return s.ColumnInt(0); });
  if (!found.ok()) return found.status();
  return found->has_value();
}

Status StudyStore::RevokeAdminSession(const std::string& sha256, const std::string& now) {
  return db_.Run(
      "UPDATE admin_sessions SET revoked_at = ? WHERE id_sha256 = ? AND revoked_at IS NULL", now,
      sha256);
}

Status StudyStore::DeleteExpiredAdminSessions(const std::string& now) {
  return db_.Run("DELETE FROM admin_sessions WHERE expires_at <= ?", now);
}

Status StudyStore::InsertPosteriorSnapshot(std::int64_t participant_id,
                                           const PosteriorSnapshotRow& row) {
  return db_.Run(
      "INSERT INTO posterior_snapshots (participant_id, block_position, answer_count, "
      "mean_w_json, mean_alpha, step_size, samples_json, sd_w_json, sd_alpha, mean_sigma, "
      "sd_sigma) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      participant_id, row.block_position, row.answer_count, row.mean_w_json, row.mean_alpha,
      row.step_size, row.samples_json, row.sd_w_json, row.sd_alpha, row.mean_sigma, row.sd_sigma);
}

StatusOr<std::vector<PosteriorSnapshotRow>> StudyStore::LoadPosteriorSnapshots(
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
