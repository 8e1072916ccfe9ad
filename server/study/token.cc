#include "study/token.h"

#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/random.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace scalestudy::study {
namespace {

constexpr int kTokenBytes = 24;  // 192 bits
constexpr char kBase64Url[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

std::string Base64Url(const std::uint8_t* bytes, int n) {  // n a multiple of 3: no padding
  std::string out;
  for (int i = 0; i < n; i += 3) {  // 3 bytes -> 4 characters
    const std::uint32_t v =
        (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    for (int shift = 18; shift >= 0; shift -= 6) out += kBase64Url[(v >> shift) & 63];
  }
  return out;
}

}  // namespace

base::Status RandomBytes(std::uint8_t* out, size_t n) {
  size_t filled = 0;
  while (filled < n) {
    const ssize_t got = getrandom(out + filled, n - filled, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      return base::Status::Error(std::string("getrandom failed: ") + std::strerror(errno));
    }
    filled += static_cast<size_t>(got);
  }
  return base::Status::Ok();
}

base::StatusOr<std::string> GenerateToken() {
  std::uint8_t bytes[kTokenBytes];
  if (auto s = RandomBytes(bytes, sizeof(bytes)); !s.ok()) return s;
  return Base64Url(bytes, kTokenBytes);
}

std::string DeriveToken(std::string_view key, std::string_view nonce) {
  const Digest mac =
      HmacSha256(key, std::string("scalestudy participant token v1") + '\0' + std::string(nonce));
  return Base64Url(mac.data(), kTokenBytes);
}

std::string LinkSecretFingerprint(std::string_view key) {
  return ToHex(HmacSha256(key, "scalestudy link secret fingerprint v1"));
}

bool LooksLikeToken(std::string_view token) {
  if (token.size() != kTokenBytes / 3 * 4) return false;
  for (char c : token) {
    if (std::strchr(kBase64Url, c) == nullptr || c == '\0') return false;
  }
  return true;
}

Digest Sha256(std::string_view data) {
  Digest digest{};
  unsigned int size = 0;
  // Fails only when libcrypto cannot allocate its context: not a state to continue in.
  if (EVP_Digest(data.data(), data.size(), digest.data(), &size, EVP_sha256(), nullptr) != 1 ||
      size != digest.size())
    std::abort();
  return digest;
}

std::string ToHex(std::span<const std::uint8_t> bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (std::uint8_t byte : bytes) {
    hex += kHex[byte >> 4];
    hex += kHex[byte & 15];
  }
  return hex;
}

std::string Sha256Hex(std::string_view data) { return ToHex(Sha256(data)); }

Digest HmacSha256(std::string_view key, std::string_view message) {
  Digest mac{};
  unsigned int size = 0;
  if (HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
           reinterpret_cast<const unsigned char*>(message.data()), message.size(), mac.data(),
           &size) == nullptr ||
      size != mac.size())
    std::abort();
  return mac;
}

}  // namespace scalestudy::study
