// What `scalestudy accounts` does to a study database's experimenter accounts (admin_auth.h
// checks them at login): each change in one transaction with its audit-log row, by `actor` (the
// command names the machine's user). A new or reset account gets a one-time setup link's token
// (valid AdminAuth::kSetupLinkLifetime; only its SHA-256 is stored) for its first password.
#ifndef SERVER_STUDY_ACCOUNTS_H_
#define SERVER_STUDY_ACCOUNTS_H_

#include <string>
#include <vector>

#include "base/status.h"
#include "store/account_store.h"
#include "store/database.h"

namespace scalestudy::study {

struct SetupLink {
  std::string email;
  std::string token;       // for /admin/setup#<token>
  std::string expires_at;  // UTC ISO 8601
};

// kInvalidArgument (field "email") for an address that is not one; kConflict when it has an
// account; kInvalidArgument (field "role") for a role other than superuser or experimenter.
base::StatusOr<SetupLink> AddAccount(store::Database& db, const std::string& email,
                                     const std::string& role, const std::string& actor);
// A new setup link; the password is cleared and every session of the account revoked.
base::StatusOr<SetupLink> ResetAccount(store::Database& db, const std::string& email,
                                       const std::string& actor);
// A disabled account cannot log in, and its sessions are revoked.
base::Status SetAccountDisabled(store::Database& db, const std::string& email, bool disabled,
                                const std::string& actor);
// Makes the account a member of `study_id` as owner, analyst or viewer (or changes its role).
base::Status GrantStudyRole(store::Database& db, const std::string& email,
                            const std::string& study_id, const std::string& role,
                            const std::string& actor);
base::Status RevokeStudyRole(store::Database& db, const std::string& email,
                             const std::string& study_id, const std::string& actor);

struct AccountListing {
  store::AccountRow account;
  std::vector<store::MembershipRow> memberships;
};
base::StatusOr<std::vector<AccountListing>> ListAccounts(store::Database& db);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_ACCOUNTS_H_
