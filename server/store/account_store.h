// The experimenters' accounts (migration 0012): people by email with a server role, their
// memberships of studies with a study role, and the audit log (rows only ever inserted). On one
// connection, inside the caller's Transaction where one is needed. Passwords are stored only as
// the hashes the caller made (study/accounts.h); setup links only as their tokens' SHA-256.
#ifndef SERVER_STORE_ACCOUNT_STORE_H_
#define SERVER_STORE_ACCOUNT_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

struct AccountRow {
  std::int64_t id = 0;
  std::string email, role;  // role: "superuser" or "experimenter"
  std::optional<std::string> password_hash;
  std::optional<std::string> setup_expires_at;
  bool disabled = false;
  std::string created_at;
};

struct MembershipRow {
  std::string study_id;
  std::int64_t account_id = 0;
  std::string email, role;  // role: "owner", "analyst" or "viewer"
};

struct AuditRow {
  std::int64_t id = 0;
  std::string at, actor, action;
  std::optional<std::string> study_id;
  std::string detail, address;
};

class AccountStore {
 public:
  explicit AccountStore(Database& db) : db_(db) {}

  // kConflict (field "email") when the email has an account already.
  StatusOr<std::int64_t> InsertAccount(const std::string& email, const std::string& role,
                                       const std::string& setup_sha256,
                                       const std::string& setup_expires_at);
  StatusOr<std::optional<AccountRow>> FindByEmail(const std::string& email);
  StatusOr<std::optional<AccountRow>> FindById(std::int64_t id);
  // The account whose setup link's token has this SHA-256 and has not expired at `now`.
  StatusOr<std::optional<AccountRow>> FindBySetup(const std::string& setup_sha256,
                                                  const std::string& now);
  StatusOr<std::vector<AccountRow>> List();
  // Sets the password's hash and uses up the setup link.
  Status SetPassword(std::int64_t id, const std::string& password_hash);
  // A new setup link; the password is cleared (a reset).
  Status ResetSetup(std::int64_t id, const std::string& setup_sha256,
                    const std::string& expires_at);
  Status SetDisabled(std::int64_t id, bool disabled);
  // Revokes every login session of the account.
  Status RevokeSessions(std::int64_t id, const std::string& now);

  // Makes `account_id` a member of the study with `role`, or changes their role.
  Status SetMember(const std::string& study_id, std::int64_t account_id, const std::string& role);
  // Whether there was such a membership.
  StatusOr<bool> RemoveMember(const std::string& study_id, std::int64_t account_id);
  StatusOr<std::optional<std::string>> MemberRole(const std::string& study_id,
                                                  std::int64_t account_id);
  StatusOr<std::vector<MembershipRow>> Members(const std::string& study_id);
  StatusOr<std::vector<MembershipRow>> Memberships(std::int64_t account_id);

  Status InsertAudit(const std::string& actor, const std::string& action,
                     const std::optional<std::string>& study_id, const std::string& detail,
                     const std::string& address);
  // The audit log, oldest first: of one study, or (nullopt) every row.
  StatusOr<std::vector<AuditRow>> Audit(const std::optional<std::string>& study_id);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_ACCOUNT_STORE_H_
