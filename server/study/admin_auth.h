// The experimenters' admin token: from SCALESTUDY_ADMIN_TOKEN, or generated at first start,
// printed once and stored only as a SHA-256. Checked in constant time. No default credentials.
#ifndef SERVER_STUDY_ADMIN_AUTH_H_
#define SERVER_STUDY_ADMIN_AUTH_H_

#include <optional>
#include <string>
#include <string_view>

#include "learner/status.h"
#include "store/database.h"
#include "study/token.h"

namespace scalestudy::study {

class AdminAuth {
 public:
  // With `environment_token` (at least 16 characters), that token; otherwise the one stored in
  // `db`, generating and storing one when there is none: then `*generated` is set to it, for the
  // caller to print once.
  static learner::StatusOr<AdminAuth> Initialize(
      store::Database& db, const std::optional<std::string>& environment_token,
      std::string* generated);

  // Whether `presented` is the admin token (compares SHA-256 digests in constant time).
  bool Check(std::string_view presented) const;

 private:
  explicit AdminAuth(Digest expected) : expected_(expected) {}
  Digest expected_;
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_ADMIN_AUTH_H_
