#include "study/accounts.h"

#include <algorithm>
#include <cctype>

#include "store/study_export.h"
#include "study/admin_auth.h"
#include "study/token.h"
#include "study/utc_time.h"

namespace scalestudy::study {
namespace {

// Lower case, and the shape of an address: one @ with text on both sides, no spaces.
base::StatusOr<std::string> NormalEmail(const std::string& email) {
  std::string out = email;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const size_t at = out.find('@');
  const bool shaped = out.size() <= 254 && at != std::string::npos && at > 0 &&
                      at + 1 < out.size() && out.find('@', at + 1) == std::string::npos &&
                      std::none_of(out.begin(), out.end(), [](unsigned char c) {
                        return std::isspace(c) || std::iscntrl(c);
                      });
  if (!shaped)
    return base::Status::InvalidArgument("email", "'" + email + "' is not an email address");
  return out;
}

base::StatusOr<store::AccountRow> Existing(store::AccountStore& accounts,
                                           const std::string& email) {
  auto normal = NormalEmail(email);
  if (!normal.ok()) return normal.status();
  auto found = accounts.FindByEmail(*normal);
  if (!found.ok()) return found.status();
  if (!found->has_value()) return base::Status::NotFound("email", "no account for " + *normal);
  return **found;
}

// Runs `change` in one transaction with its audit row.
template <typename Change>
auto InTransaction(store::Database& db, Change change) -> decltype(change()) {
  auto transaction = store::Transaction::Begin(db);
  if (!transaction.ok()) return transaction.status();
  auto result = change();
  if (!result.ok()) return result;
  if (base::Status s = (*transaction)->Commit(); !s.ok()) return s;
  return result;
}

base::StatusOr<std::pair<std::string, std::string>> NewSetupToken() {
  auto token = GenerateToken();
  if (!token.ok()) return token.status();
  return std::pair{*token, UtcTimestamp(WallClock::now() + AdminAuth::kSetupLinkLifetime)};
}

}  // namespace

base::StatusOr<SetupLink> AddAccount(store::Database& db, const std::string& email,
                                     const std::string& role, const std::string& actor) {
  auto normal = NormalEmail(email);
  if (!normal.ok()) return normal.status();
  if (role != "superuser" && role != "experimenter")
    return base::Status::InvalidArgument(
        "role", "--role must be superuser or experimenter, not '" + role + "'");
  auto token = NewSetupToken();
  if (!token.ok()) return token.status();
  return InTransaction(db, [&]() -> base::StatusOr<SetupLink> {
    store::AccountStore accounts(db);
    auto id = accounts.InsertAccount(*normal, role, Sha256Hex(token->first), token->second);
    if (!id.ok()) return id.status();
    if (base::Status s =
            accounts.InsertAudit(actor, "account_add", std::nullopt, *normal + " as " + role, "");
        !s.ok())
      return s;
    return SetupLink{*normal, token->first, token->second};
  });
}

base::StatusOr<SetupLink> ResetAccount(store::Database& db, const std::string& email,
                                       const std::string& actor) {
  auto token = NewSetupToken();
  if (!token.ok()) return token.status();
  return InTransaction(db, [&]() -> base::StatusOr<SetupLink> {
    store::AccountStore accounts(db);
    auto account = Existing(accounts, email);
    if (!account.ok()) return account.status();
    if (base::Status s = accounts.ResetSetup(account->id, Sha256Hex(token->first), token->second);
        !s.ok())
      return s;
    if (base::Status s = accounts.RevokeSessions(account->id, UtcTimestamp(WallClock::now()));
        !s.ok())
      return s;
    if (base::Status s =
            accounts.InsertAudit(actor, "account_reset", std::nullopt, account->email, "");
        !s.ok())
      return s;
    return SetupLink{account->email, token->first, token->second};
  });
}

base::Status SetAccountDisabled(store::Database& db, const std::string& email, bool disabled,
                                const std::string& actor) {
  auto done = InTransaction(db, [&]() -> base::StatusOr<bool> {
    store::AccountStore accounts(db);
    auto account = Existing(accounts, email);
    if (!account.ok()) return account.status();
    if (base::Status s = accounts.SetDisabled(account->id, disabled); !s.ok()) return s;
    if (disabled)
      if (base::Status s = accounts.RevokeSessions(account->id, UtcTimestamp(WallClock::now()));
          !s.ok())
        return s;
    if (base::Status s =
            accounts.InsertAudit(actor, disabled ? "account_disable" : "account_enable",
                                 std::nullopt, account->email, "");
        !s.ok())
      return s;
    return true;
  });
  return done.ok() ? base::Status::Ok() : done.status();
}

base::Status GrantStudyRole(store::Database& db, const std::string& email,
                            const std::string& study_id, const std::string& role,
                            const std::string& actor) {
  if (!ParseStudyRole(role))
    return base::Status::InvalidArgument(
        "role", "--role must be owner, analyst or viewer, not '" + role + "'");
  auto done = InTransaction(db, [&]() -> base::StatusOr<bool> {
    store::AccountStore accounts(db);
    auto account = Existing(accounts, email);
    if (!account.ok()) return account.status();
    // A typo must not grant a study that may appear later under that id.
    auto studies = store::StudyIds(db);
    if (!studies.ok()) return studies.status();
    if (std::find(studies->begin(), studies->end(), study_id) == studies->end()) {
      std::string known;
      for (const std::string& id : *studies) known += (known.empty() ? "" : ", ") + id;
      return base::Status::NotFound("study", "no study '" + study_id + "' in this database (" +
                                                 (known.empty() ? "none yet" : known) +
                                                 "); serve it once first");
    }
    if (base::Status s = accounts.SetMember(study_id, account->id, role); !s.ok()) return s;
    if (base::Status s = accounts.InsertAudit(actor, "member_grant", study_id,
                                              account->email + " as " + role, "");
        !s.ok())
      return s;
    return true;
  });
  return done.ok() ? base::Status::Ok() : done.status();
}

base::Status RevokeStudyRole(store::Database& db, const std::string& email,
                             const std::string& study_id, const std::string& actor) {
  auto done = InTransaction(db, [&]() -> base::StatusOr<bool> {
    store::AccountStore accounts(db);
    auto account = Existing(accounts, email);
    if (!account.ok()) return account.status();
    auto removed = accounts.RemoveMember(study_id, account->id);
    if (!removed.ok()) return removed.status();
    if (!*removed)
      return base::Status::NotFound("study", account->email + " is no member of " + study_id);
    if (base::Status s = accounts.InsertAudit(actor, "member_revoke", study_id, account->email, "");
        !s.ok())
      return s;
    return true;
  });
  return done.ok() ? base::Status::Ok() : done.status();
}

base::StatusOr<std::vector<AccountListing>> ListAccounts(store::Database& db) {
  store::AccountStore accounts(db);
  auto rows = accounts.List();
  if (!rows.ok()) return rows.status();
  std::vector<AccountListing> out;
  for (const store::AccountRow& row : *rows) {
    auto memberships = accounts.Memberships(row.id);
    if (!memberships.ok()) return memberships.status();
    out.push_back({row, *memberships});
  }
  return out;
}

}  // namespace scalestudy::study
