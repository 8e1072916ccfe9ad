// Experimenters' passwords: argon2id through libsodium's crypto_pwhash_str (a self-describing
// string with its salt and limits: OPSLIMIT_INTERACTIVE, MEMLIMIT_INTERACTIVE = 64 MiB), checked
// with crypto_pwhash_str_verify. Only the hash is ever stored.
#ifndef SERVER_STUDY_PASSWORDS_H_
#define SERVER_STUDY_PASSWORDS_H_

#include <string>
#include <string_view>

#include "base/status.h"

namespace scalestudy::study {

inline constexpr size_t kMinPasswordLength = 10;
inline constexpr size_t kMaxPasswordLength = 1024;

// kInvalidArgument (field "password") for a password shorter than kMinPasswordLength or longer
// than kMaxPasswordLength; kInternal when libsodium fails (out of memory).
base::StatusOr<std::string> HashPassword(std::string_view password);
// Whether `password` is the one `hash` was made from.
bool VerifyPassword(const std::string& hash, std::string_view password);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_PASSWORDS_H_
