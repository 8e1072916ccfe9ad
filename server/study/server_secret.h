// The server's secret key for participant tokens (token.h: token = HMAC(key, nonce)). It lives in
// a file beside the database, never in it, so a copy of the database alone cannot recreate
// anyone's participant link. Back it up with the database: the engine refuses to start on a
// database whose participants' tokens the key does not reproduce.
#ifndef SERVER_STUDY_SERVER_SECRET_H_
#define SERVER_STUDY_SERVER_SECRET_H_

#include <string>

#include "base/status.h"

namespace scalestudy::study {

// Reads the key from `path` (64 hex digits), or creates the file (mode 0600) with 32 random bytes
// when it does not exist. Returns the key's bytes.
base::StatusOr<std::string> LoadOrCreateSecret(const std::string& path);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_SERVER_SECRET_H_
