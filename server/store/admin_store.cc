#include "store/admin_store.h"

#include "store/query_rows.h"
#include "store/step_table.h"

namespace scalestudy::store {

StatusOr<std::optional<std::string>> AdminStore::StoredProtocolSha256(const std::string& study_id) {
  return QueryOne<std::string>(
      db_.Query("SELECT protocol_sha256 FROM studies WHERE id = ?", study_id),
      [](const Statement& s) { return s.ColumnText(0); });
}

StatusOr<bool> AdminStore::IsOpen(const std::string& study_id) {
  auto open = QueryInt(db_.Query("SELECT is_open FROM studies WHERE id = ?", study_id));
  if (!open.ok()) return open.status();
  return *open == 1;
}

Status AdminStore::SetOpen(const std::string& study_id, bool open) {
  return db_.Run("UPDATE studies SET is_open = ? WHERE id = ?", open, study_id);
}

StatusOr<StudyCounts> AdminStore::Counts(const std::string& study_id, const StepKinds& kinds) {
  std::string answers = "0";
  for (const StepTable* table : kinds.tables) {
    if (!table->progress_answers) continue;
    if (!IsPlainSqlName(table->name))
      return Status::InvalidArgument(table->name, "not a plain SQL name");
    answers += " + (SELECT COUNT(*) FROM " + table->name +
               " t JOIN steps s ON s.id = t.step_id JOIN participants q ON q.id = "
               "s.participant_id WHERE q.study_id = ?1 AND q.preview = 0)";
  }
  auto row = QueryOne<StudyCounts>(
      db_.Query("SELECT COALESCE(SUM(1 - preview), 0), COALESCE(SUM(CASE WHEN status = "
                "'completed' AND preview = 0 THEN 1 ELSE 0 END), 0), " +
                    answers + ", COALESCE(SUM(preview), 0) FROM participants WHERE study_id = ?1",
                study_id),
      [](const Statement& s) {
        return StudyCounts{s.ColumnInt(0), s.ColumnInt(1), s.ColumnInt(2), s.ColumnInt(3)};
      });
  if (!row.ok()) return row.status();
  return row->value_or(StudyCounts{});
}

StatusOr<std::optional<std::string>> AdminStore::AdminTokenHash() {
  return QueryOne<std::string>(
      db_.Query("SELECT token_sha256 FROM admin_tokens ORDER BY id DESC LIMIT 1"),
      [](const Statement& s) { return s.ColumnText(0); });
}

Status AdminStore::InsertAdminToken(const std::string& sha256) {
  return db_.Run("INSERT INTO admin_tokens (token_sha256) VALUES (?)", sha256);
}

Status AdminStore::InsertAdminSession(const std::string& sha256, const std::string& created_at,
                                      const std::string& expires_at,
                                      std::optional<std::int64_t> account_id) {
  return db_.Run(
      "INSERT INTO admin_sessions (id_sha256, created_at, expires_at, account_id) "
      "VALUES (?, ?, ?, ?)",
      sha256, created_at, expires_at, account_id);
}

StatusOr<std::optional<AdminSessionOwner>> AdminStore::AdminSessionOwnerOf(
    const std::string& sha256, const std::string& now) {
  return QueryOne<AdminSessionOwner>(
      db_.Query("SELECT s.account_id, a.email, a.role, a.disabled FROM admin_sessions s LEFT JOIN "
                "accounts a ON a.id = s.account_id WHERE s.id_sha256 = ? AND s.revoked_at IS "
                "NULL AND s.expires_at > ?",
                sha256, now),
      [](const Statement& s) {
        AdminSessionOwner owner;
        if (!s.ColumnIsNull(0)) {
          owner.account_id = s.ColumnInt(0);
          owner.email = s.ColumnText(1);
          owner.role = s.ColumnText(2);
          owner.disabled = s.ColumnInt(3) != 0;
        }
        return owner;
      });
}

StatusOr<bool> AdminStore::AdminSessionValid(const std::string& sha256, const std::string& now) {
  auto found = QueryOne<std::int64_t>(
      db_.Query("SELECT 1 FROM admin_sessions WHERE id_sha256 = ? AND revoked_at IS NULL AND "
                "expires_at > ?",
                sha256, now),
      [](const Statement& s) { return s.ColumnInt(0); });
  if (!found.ok()) return found.status();
  return found->has_value();
}

Status AdminStore::RevokeAdminSession(const std::string& sha256, const std::string& now) {
  return db_.Run(
      "UPDATE admin_sessions SET revoked_at = ? WHERE id_sha256 = ? AND revoked_at IS NULL", now,
      sha256);
}

Status AdminStore::DeleteExpiredAdminSessions(const std::string& now) {
  return db_.Run("DELETE FROM admin_sessions WHERE expires_at <= ?", now);
}

StatusOr<std::string> AdminStore::SettleLinkSecretFingerprint(const std::string& fingerprint) {
  if (Status s =
          db_.Run("INSERT INTO link_secrets (id, fingerprint) VALUES (1, ?) ON CONFLICT DO NOTHING",
                  fingerprint);
      !s.ok())
    return s;
  auto stored =
      QueryOne<std::string>(db_.Query("SELECT fingerprint FROM link_secrets WHERE id = 1"),
                            [](const Statement& s) { return s.ColumnText(0); });
  if (!stored.ok()) return stored.status();
  if (!stored->has_value()) return Status::Error("the link secret's fingerprint was not stored");
  return **stored;
}

}  // namespace scalestudy::store
