#include "study/token.h"

#include <sys/random.h>

#include <cerrno>
#include <cstring>

namespace scalestudy::study {
namespace {

constexpr int kTokenBytes = 24;  // 192 bits
constexpr char kBase64Url[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

constexpr std::uint32_t kRoundConstants[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

std::uint32_t Rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

void Compress(std::uint32_t state[8], const std::uint8_t block[64]) {
  std::uint32_t w[64];
  for (int i = 0; i < 16; ++i) {
    w[i] = (std::uint32_t{block[4 * i]} << 24) | (std::uint32_t{block[4 * i + 1]} << 16) |
           (std::uint32_t{block[4 * i + 2]} << 8) | std::uint32_t{block[4 * i + 3]};
  }
  for (int i = 16; i < 64; ++i) {
    const std::uint32_t s0 = Rotr(w[i - 15], 7) ^ Rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const std::uint32_t s1 = Rotr(w[i - 2], 17) ^ Rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  std::uint32_t a = state[0], b = state[1], c = state[2], d = state[3], e = state[4], f = state[5],
                g = state[6], h = state[7];
  for (int i = 0; i < 64; ++i) {
    const std::uint32_t t1 = h + (Rotr(e, 6) ^ Rotr(e, 11) ^ Rotr(e, 25)) + ((e & f) ^ (~e & g)) +
                             kRoundConstants[i] + w[i];
    const std::uint32_t t2 =
        (Rotr(a, 2) ^ Rotr(a, 13) ^ Rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    h = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  state[0] += a, state[1] += b, state[2] += c, state[3] += d;
  state[4] += e, state[5] += f, state[6] += g, state[7] += h;
}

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

learner::Status RandomBytes(std::uint8_t* out, size_t n) {
  size_t filled = 0;
  while (filled < n) {
    const ssize_t got = getrandom(out + filled, n - filled, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      return learner::Status::Error(std::string("getrandom failed: ") + std::strerror(errno));
    }
    filled += static_cast<size_t>(got);
  }
  return learner::Status::Ok();
}

learner::StatusOr<std::string> GenerateToken() {
  std::uint8_t bytes[kTokenBytes];
  if (auto s = RandomBytes(bytes, sizeof(bytes)); !s.ok()) return s;
  return Base64Url(bytes, kTokenBytes);
}

std::string DeriveToken(std::string_view key, std::string_view nonce) {
  const Digest mac =
      HmacSha256(key, std::string("scalestudy participant token v1") + '\0' + std::string(nonce));
  return Base64Url(mac.data(), kTokenBytes);
}

bool LooksLikeToken(std::string_view token) {
  if (token.size() != kTokenBytes / 3 * 4) return false;
  for (char c : token) {
    if (std::strchr(kBase64Url, c) == nullptr || c == '\0') return false;
  }
  return true;
}

Digest Sha256(std::string_view data) {
  std::uint32_t state[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                            0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const std::uint64_t bit_length = static_cast<std::uint64_t>(data.size()) * 8;
  size_t i = 0;
  for (; i + 64 <= data.size(); i += 64)
    Compress(state, reinterpret_cast<const std::uint8_t*>(data.data() + i));
  std::uint8_t tail[128] = {};
  const size_t rest = data.size() - i;
  std::memcpy(tail, data.data() + i, rest);
  tail[rest] = 0x80;
  const size_t tail_size = rest + 1 + 8 <= 64 ? 64 : 128;
  for (int b = 0; b < 8; ++b)
    tail[tail_size - 1 - b] = static_cast<std::uint8_t>(bit_length >> (8 * b));
  Compress(state, tail);
  if (tail_size == 128) Compress(state, tail + 64);
  Digest digest;
  for (int w = 0; w < 8; ++w) {
    for (int b = 0; b < 4; ++b)
      digest[4 * w + b] = static_cast<std::uint8_t>(state[w] >> (24 - 8 * b));
  }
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
  constexpr size_t kBlock = 64;
  std::string block_key(key);
  if (block_key.size() > kBlock) {
    const Digest hashed = Sha256(block_key);
    block_key.assign(reinterpret_cast<const char*>(hashed.data()), hashed.size());
  }
  block_key.resize(kBlock, '\0');
  std::string inner(kBlock, '\0'), outer(kBlock, '\0');
  for (size_t i = 0; i < kBlock; ++i) {
    inner[i] = static_cast<char>(block_key[i] ^ 0x36);
    outer[i] = static_cast<char>(block_key[i] ^ 0x5c);
  }
  const Digest inner_hash = Sha256(inner.append(message));
  return Sha256(outer.append(reinterpret_cast<const char*>(inner_hash.data()), inner_hash.size()));
}

}  // namespace scalestudy::study
