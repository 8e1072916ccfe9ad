// Participant tokens: unguessable, URL-safe, stored only as a hash.
#ifndef SERVER_STUDY_TOKEN_H_
#define SERVER_STUDY_TOKEN_H_

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "base/status.h"

namespace scalestudy::study {

using Digest = std::array<std::uint8_t, 32>;

// Fills out[0..n) from the kernel's CSPRNG (getrandom).
base::Status RandomBytes(std::uint8_t* out, size_t n);

// 192 random bits from the kernel's CSPRNG (getrandom), as 32 base64url characters
// (A-Z a-z 0-9 - _), no padding. An error only if the kernel refuses randomness.
base::StatusOr<std::string> GenerateToken();

// Whether `token` has the shape GenerateToken makes (cheap check before any lookup).
bool LooksLikeToken(std::string_view token);

// The token of a participant: the first 192 bits of HMAC-SHA256(key, label || nonce) in
// base64url (the same shape as GenerateToken). The database stores only the nonce and the
// token's hash; the key lives outside it (server_secret.h), so the token can be given again to a
// participant who resumes (same Prolific id) but not recomputed from a copy of the database.
std::string DeriveToken(std::string_view key, std::string_view nonce);

// What the database keeps of the key, so that every server on it can tell it uses the same one:
// HMAC-SHA256(key, "scalestudy link secret fingerprint v1") in hex. It reveals nothing of the key
// and makes no token (tokens are HMACs of another label).
std::string LinkSecretFingerprint(std::string_view key);

// SHA-256 (FIPS 180-4, OpenSSL libcrypto) of `data`, and as 64 lower-case hex digits (what the
// database stores).
Digest Sha256(std::string_view data);
std::string Sha256Hex(std::string_view data);
std::string ToHex(std::span<const std::uint8_t> bytes);

// HMAC-SHA256 (RFC 2104, OpenSSL libcrypto) of `message` under `key`.
Digest HmacSha256(std::string_view key, std::string_view message);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_TOKEN_H_
