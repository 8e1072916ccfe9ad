// The experimenters' credentials. The admin token comes from SCALESTUDY_ADMIN_TOKEN, or is
// generated at first start, printed once and stored only as a SHA-256; it is compared in constant
// time, and whoever holds it is a superuser. Accounts (`scalestudy accounts`, store/
// account_store.h) log in by email and password (argon2id, passwords.h). A login exchanges the
// token or the password for a session: a random id for the browser's cookie, stored hashed,
// valid for kSessionLifetime unless revoked by logout (or the account's disabling or reset). A
// superuser may do everything in every study; an experimenter only what their role in a study
// allows (StudyRole). No default credentials. Thread-safe.
#ifndef SERVER_STUDY_ADMIN_AUTH_H_
#define SERVER_STUDY_ADMIN_AUTH_H_

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "base/status.h"
#include "store/account_store.h"
#include "store/database.h"
#include "study/token.h"
#include "study/utc_time.h"

namespace scalestudy::study {

// Who sent an admin request.
struct AdminIdentity {
  std::optional<std::int64_t> account_id;  // nullopt: the admin token (or its login session)
  std::string email;                       // the account's; "" for the admin token
  bool superuser = true;
  // As the audit log names them: the email, or "admin token".
  std::string Actor() const { return account_id ? email : "admin token"; }
};

// A member's role in one study, in increasing power; a superuser is every study's owner.
enum class StudyRole { kViewer, kAnalyst, kOwner };
std::string_view ToString(StudyRole role);
std::optional<StudyRole> ParseStudyRole(std::string_view text);

class AdminAuth {
 public:
  static constexpr std::chrono::hours kSetupLinkLifetime{72};
  static constexpr std::chrono::hours kSessionLifetime{12};

  // Opens its own connection to the study database `database` (a file or a PostgreSQL URI). With
  // `environment_token` (at least 16 characters), that token; otherwise the one stored there,
  // generating and storing one when there is none: then `*generated` is set to it, for the
  // caller to print once. `clock` (null: the system's) dates the sessions.
  static base::StatusOr<std::unique_ptr<AdminAuth>> Open(
      const std::string& database, const std::optional<std::string>& environment_token,
      std::string* generated, std::function<WallClock::time_point()> clock = nullptr);

  // Whether `presented` is the admin token (compares SHA-256 digests in constant time).
  bool CheckToken(std::string_view presented) const;

  // The account with `email` when `password` is its password and it is not disabled; nullopt
  // otherwise (an unknown email costs a hash too, so timing does not tell which).
  base::StatusOr<std::optional<AdminIdentity>> CheckPassword(const std::string& email,
                                                             std::string_view password);
  // Sets the password of the account whose setup link holds `setup_token` (unexpired), using the
  // link up; kNotFound (field "token") for a used, expired or unknown link, kInvalidArgument
  // (field "password") for a password too short.
  base::StatusOr<AdminIdentity> CompleteSetup(std::string_view setup_token,
                                              std::string_view password);

  // A new session's id (32 base64url characters) for `who`, for the login cookie; only its hash
  // is stored.
  base::StatusOr<std::string> StartSession(const AdminIdentity& who = {});
  // Who started the session `id`, if it is valid (started, not revoked, not expired, its account
  // not disabled). A storage failure counts as no.
  std::optional<AdminIdentity> Session(std::string_view id);
  bool CheckSession(std::string_view id) { return Session(id).has_value(); }
  // Revokes the session `id` (logout); unknown ids are ignored.
  base::Status EndSession(std::string_view id);

  // `who`'s role in study `study_id`: owner for a superuser, the membership's for an account,
  // nullopt for a non-member.
  base::StatusOr<std::optional<StudyRole>> RoleIn(const AdminIdentity& who,
                                                  const std::string& study_id);
  // Appends a row to the audit log: `actor` did `action` (in `study_id`) from `address`.
  base::Status Audit(const std::string& actor, const std::string& action,
                     const std::optional<std::string>& study_id, const std::string& detail,
                     const std::string& address);
  // The audit log, oldest first: of one study, or (nullopt) of the whole server.
  base::StatusOr<std::vector<store::AuditRow>> AuditLog(const std::optional<std::string>& study_id);

 private:
  AdminAuth(Digest expected, std::unique_ptr<store::Database> db,
            std::function<WallClock::time_point()> clock);
  std::string Now() const;
  // The connection, reconnected first if it was lost (a PostgreSQL restart). Under mutex_.
  store::Database& Connection();

  const Digest expected_;
  std::function<WallClock::time_point()> clock_;
  std::mutex mutex_;  // guards db_ (one connection)
  std::unique_ptr<store::Database> db_;
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_ADMIN_AUTH_H_
