// Limits on what one request, or one address, may ask of the server, beyond the library's own
// (body size, request line and header line lengths, read and write timeouts).
#ifndef SERVER_HTTP_REQUEST_LIMITS_H_
#define SERVER_HTTP_REQUEST_LIMITS_H_

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

namespace scalestudy::http {

// Request bodies may nest JSON arrays and objects this deep at most (the API's deepest is 4).
inline constexpr int kMaxJsonDepth = 32;
// All header lines of a request together, in bytes, and their number.
inline constexpr size_t kMaxHeaderBytes = 16 * 1024;
inline constexpr size_t kMaxHeaderCount = 64;

// True when `text` nests [ and { at most `max_depth` deep, brackets inside JSON strings not
// counted. Does not validate the JSON (the parser does); linear, no recursion.
bool JsonNestingWithin(std::string_view text, int max_depth);

// Slows down guessing of participant links: an address that has had `max_failures` unknown-token
// answers within `window` gets 429 for the rest of that window. Thread-safe; memory is bounded by
// forgetting addresses whose window has passed.
class UnknownTokenLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  UnknownTokenLimiter(int max_failures = 30, std::chrono::seconds window = std::chrono::seconds(60))
      : max_failures_(max_failures), window_(window) {}

  // Seconds until `address` may try again; 0 when it may now.
  long RetryAfterSeconds(const std::string& address, Clock::time_point now = Clock::now());
  void RecordUnknownToken(const std::string& address, Clock::time_point now = Clock::now());

 private:
  struct Window {
    Clock::time_point start;
    int failures = 0;
  };
  void ForgetOld(Clock::time_point now);

  const int max_failures_;
  const std::chrono::seconds window_;
  std::mutex mutex_;
  std::unordered_map<std::string, Window> windows_;
  Clock::time_point last_sweep_{};
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_REQUEST_LIMITS_H_
