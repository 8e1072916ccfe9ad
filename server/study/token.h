// Participant tokens: unguessable, URL-safe, stored only as a hash.
#ifndef SERVER_STUDY_TOKEN_H_
#define SERVER_STUDY_TOKEN_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "learner/status.h"

namespace scalestudy::study {

// 192 random bits from the kernel's CSPRNG (getrandom), as 32 base64url characters
// (A-Z a-z 0-9 - _), no padding. An error only if the kernel refuses randomness.
learner::StatusOr<std::string> GenerateToken();

// Whether `token` has the shape GenerateToken makes (cheap check before any lookup).
bool LooksLikeToken(std::string_view token);

// SHA-256 (FIPS 180-4) of `data`, as 64 lower-case hex digits: what the database stores.
std::string Sha256Hex(std::string_view data);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_TOKEN_H_
