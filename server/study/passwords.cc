#include "study/passwords.h"

#include <sodium.h>

namespace scalestudy::study {
namespace {

bool SodiumReady() {
  static const bool ready = sodium_init() >= 0;
  return ready;
}

}  // namespace

base::StatusOr<std::string> HashPassword(std::string_view password) {
  if (password.size() < kMinPasswordLength)
    return base::Status::InvalidArgument(
        "password",
        "a password needs at least " + std::to_string(kMinPasswordLength) + " characters");
  if (password.size() > kMaxPasswordLength)
    return base::Status::InvalidArgument(
        "password",
        "a password may have at most " + std::to_string(kMaxPasswordLength) + " characters");
  if (!SodiumReady()) return base::Status::Internal("libsodium could not be initialised");
  char hash[crypto_pwhash_STRBYTES];
  if (crypto_pwhash_str(hash, password.data(), password.size(), crypto_pwhash_OPSLIMIT_INTERACTIVE,
                        crypto_pwhash_MEMLIMIT_INTERACTIVE) != 0)
    return base::Status::Internal("the password could not be hashed (out of memory)");
  return std::string(hash);
}

bool VerifyPassword(const std::string& hash, std::string_view password) {
  if (!SodiumReady() || password.size() > kMaxPasswordLength) return false;
  return crypto_pwhash_str_verify(hash.c_str(), password.data(), password.size()) == 0;
}

}  // namespace scalestudy::study
