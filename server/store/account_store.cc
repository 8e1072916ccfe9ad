#include "store/account_store.h"

#include "store/query_rows.h"

namespace scalestudy::store {
namespace {

constexpr char kAccountColumns[] =
    "id, email, role, password_hash, setup_expires_at, disabled, created_at";

AccountRow ReadAccount(const Statement& s) {
  return {s.ColumnInt(0),     s.ColumnText(1),     s.ColumnText(2), OptionalText(s, 3),
          OptionalText(s, 4), s.ColumnInt(5) != 0, s.ColumnText(6)};
}

MembershipRow ReadMembership(const Statement& s) {
  return {s.ColumnText(0), s.ColumnInt(1), s.ColumnText(2), s.ColumnText(3)};
}

}  // namespace

StatusOr<std::int64_t> AccountStore::InsertAccount(const std::string& email,
                                                   const std::string& role,
                                                   const std::string& setup_sha256,
                                                   const std::string& setup_expires_at) {
  auto existing = FindByEmail(email);
  if (!existing.ok()) return existing.status();
  if (existing->has_value())
    return Status::Conflict("email", "there is an account for " + email + " already");
  return QueryInt(db_.Query(
      "INSERT INTO accounts (email, role, setup_sha256, setup_expires_at) VALUES (?, ?, ?, ?) "
      "RETURNING id",
      email, role, setup_sha256, setup_expires_at));
}

StatusOr<std::optional<AccountRow>> AccountStore::FindByEmail(const std::string& email) {
  return QueryOne<AccountRow>(
      db_.Query(std::string("SELECT ") + kAccountColumns + " FROM accounts WHERE email = ?", email),
      ReadAccount);
}

StatusOr<std::optional<AccountRow>> AccountStore::FindById(std::int64_t id) {
  return QueryOne<AccountRow>(
      db_.Query(std::string("SELECT ") + kAccountColumns + " FROM accounts WHERE id = ?", id),
      ReadAccount);
}

StatusOr<std::optional<AccountRow>> AccountStore::FindBySetup(const std::string& setup_sha256,
                                                              const std::string& now) {
  return QueryOne<AccountRow>(
      db_.Query(std::string("SELECT ") + kAccountColumns +
                    " FROM accounts WHERE setup_sha256 = ? AND setup_expires_at > ? AND "
                    "disabled = 0",
                setup_sha256, now),
      ReadAccount);
}

StatusOr<std::vector<AccountRow>> AccountStore::List() {
  return QueryAll<AccountRow>(
      db_.Query(std::string("SELECT ") + kAccountColumns + " FROM accounts ORDER BY email"),
      ReadAccount);
}

Status AccountStore::SetPassword(std::int64_t id, const std::string& password_hash) {
  return db_.Run(
      "UPDATE accounts SET password_hash = ?, setup_sha256 = NULL, setup_expires_at = NULL "
      "WHERE id = ?",
      password_hash, id);
}

Status AccountStore::ResetSetup(std::int64_t id, const std::string& setup_sha256,
                                const std::string& expires_at) {
  return db_.Run(
      "UPDATE accounts SET password_hash = NULL, setup_sha256 = ?, setup_expires_at = ? "
      "WHERE id = ?",
      setup_sha256, expires_at, id);
}

Status AccountStore::SetDisabled(std::int64_t id, bool disabled) {
  return db_.Run("UPDATE accounts SET disabled = ? WHERE id = ?", disabled, id);
}

Status AccountStore::RevokeSessions(std::int64_t id, const std::string& now) {
  return db_.Run(
      "UPDATE admin_sessions SET revoked_at = ? WHERE account_id = ? AND revoked_at IS NULL", now,
      id);
}

Status AccountStore::SetMember(const std::string& study_id, std::int64_t account_id,
                               const std::string& role) {
  return db_.Run(
      "INSERT INTO study_members (study_id, account_id, role) VALUES (?, ?, ?) "
      "ON CONFLICT (study_id, account_id) DO UPDATE SET role = excluded.role",
      study_id, account_id, role);
}

StatusOr<bool> AccountStore::RemoveMember(const std::string& study_id, std::int64_t account_id) {
  auto removed = db_.Query("DELETE FROM study_members WHERE study_id = ? AND account_id = ?",
                           study_id, account_id);
  if (!removed.ok()) return removed.status();
  if (Status s = removed->Run(); !s.ok()) return s;
  return removed->Changes() > 0;
}

StatusOr<std::optional<std::string>> AccountStore::MemberRole(const std::string& study_id,
                                                              std::int64_t account_id) {
  return QueryOne<std::string>(
      db_.Query("SELECT role FROM study_members WHERE study_id = ? AND account_id = ?", study_id,
                account_id),
      [](const Statement& s) { return s.ColumnText(0); });
}

StatusOr<std::vector<MembershipRow>> AccountStore::Members(const std::string& study_id) {
  return QueryAll<MembershipRow>(
      db_.Query("SELECT m.study_id, m.account_id, a.email, m.role FROM study_members m JOIN "
                "accounts a ON a.id = m.account_id WHERE m.study_id = ? ORDER BY a.email",
                study_id),
      ReadMembership);
}

StatusOr<std::vector<MembershipRow>> AccountStore::Memberships(std::int64_t account_id) {
  return QueryAll<MembershipRow>(
      db_.Query("SELECT m.study_id, m.account_id, a.email, m.role FROM study_members m JOIN "
                "accounts a ON a.id = m.account_id WHERE m.account_id = ? ORDER BY m.study_id",
                account_id),
      ReadMembership);
}

Status AccountStore::InsertAudit(const std::string& actor, const std::string& action,
                                 const std::optional<std::string>& study_id,
                                 const std::string& detail, const std::string& address) {
  return db_.Run(
      "INSERT INTO audit_log (actor, action, study_id, detail, address) VALUES (?, ?, ?, ?, ?)",
      actor, action, study_id, detail, address);
}

StatusOr<std::vector<AuditRow>> AccountStore::Audit(const std::optional<std::string>& study_id) {
  auto read = [](const Statement& s) {
    return AuditRow{s.ColumnInt(0),     s.ColumnText(1), s.ColumnText(2), s.ColumnText(3),
                    OptionalText(s, 4), s.ColumnText(5), s.ColumnText(6)};
  };
  constexpr char kColumns[] =
      "SELECT id, at, actor, action, study_id, detail, address FROM audit_log";
  if (study_id)
    return QueryAll<AuditRow>(
        db_.Query(std::string(kColumns) + " WHERE study_id = ? ORDER BY id", *study_id), read);
  return QueryAll<AuditRow>(db_.Query(std::string(kColumns) + " ORDER BY id"), read);
}

}  // namespace scalestudy::store
