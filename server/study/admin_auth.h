// The experimenters' credentials. The admin token comes from SCALESTUDY_ADMIN_TOKEN, or is
// generated at first start, printed once and stored only as a SHA-256; it is compared in constant
// time. A login exchanges it for a session: a random id for the browser's cookie (never the token
// itself), stored hashed, valid for kSessionLifetime unless revoked by logout. No default
// credentials. Thread-safe.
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
#include "store/database.h"
#include "study/token.h"
#include "study/utc_time.h"

namespace scalestudy::study {

class AdminAuth {
 public:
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

  // A new session's id (32 base64url characters), for the login cookie; only its hash is stored.
  base::StatusOr<std::string> StartSession();
  // Whether `id` is a session that was started, is not revoked and has not expired. A storage
  // failure counts as no.
  bool CheckSession(std::string_view id);
  // Revokes the session `id` (logout); unknown ids are ignored.
  base::Status EndSession(std::string_view id);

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
