// Limits on what one request, or one address, may ask of the server. The framing limits are
// enforced by the HTTP layer while it reads (http_server.h); the rest by the routes.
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
// The request line and all header lines together, in bytes, and the number of headers.
inline constexpr size_t kMaxHeaderBytes = 16 * 1024;
inline constexpr size_t kMaxHeaderCount = 64;

// True when `text` nests [ and { at most `max_depth` deep, brackets inside JSON strings not
// counted. Does not validate the JSON (the parser does); linear, no recursion.
bool JsonNestingWithin(std::string_view text, int max_depth);

// At most `limit` events of one kind per client address within `window`: an address that has
// had `limit` events in its current window is refused (429) for the rest of that window. Used
// against guessing participant links (unknown-token answers), mass registration and admin
// password guessing. Thread-safe; memory is bounded by forgetting addresses whose window has
// passed. A limit of 0 never refuses.
class AddressRateLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  AddressRateLimiter(int limit, std::chrono::seconds window = std::chrono::seconds(60))
      : limit_(limit), window_(window) {}

  // Seconds until `address` may try again; 0 when it may now.
  long RetryAfterSeconds(const std::string& address, Clock::time_point now = Clock::now());
  // Counts one event of `address`.
  void Record(const std::string& address, Clock::time_point now = Clock::now());
  // RetryAfterSeconds and, when it is 0, Record, in one step (no two threads both get the last
  // event of a window).
  long Acquire(const std::string& address, Clock::time_point now = Clock::now());

 private:
  struct Window {
    Clock::time_point start;
    int events = 0;
  };
  void ForgetOld(Clock::time_point now);
  long RetryAfterLocked(const std::string& address, Clock::time_point now);
  void RecordLocked(const std::string& address, Clock::time_point now);

  const int limit_;
  const std::chrono::seconds window_;
  std::mutex mutex_;
  std::unordered_map<std::string, Window> windows_;
  Clock::time_point last_sweep_{};
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_REQUEST_LIMITS_H_
