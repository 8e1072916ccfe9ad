#include "http/request_limits.h"

namespace scalestudy::http {

bool JsonNestingWithin(std::string_view text, int max_depth) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;  // the escaped character, whatever it is
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) return false;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return true;
}

void UnknownTokenLimiter::ForgetOld(Clock::time_point now) {
  if (now - last_sweep_ < window_) return;
  last_sweep_ = now;
  for (auto it = windows_.begin(); it != windows_.end();)
    it = now - it->second.start >= window_ ? windows_.erase(it) : std::next(it);
}

long UnknownTokenLimiter::RetryAfterSeconds(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  ForgetOld(now);
  auto it = windows_.find(address);
  if (it == windows_.end() || it->second.failures < max_failures_) return 0;
  const auto left = it->second.start + window_ - now;
  if (left <= Clock::duration::zero()) return 0;
  return std::chrono::duration_cast<std::chrono::seconds>(left).count() + 1;
}

void UnknownTokenLimiter::RecordUnknownToken(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  Window& w = windows_[address];
  if (w.failures == 0 || now - w.start >= window_) w = Window{now, 0};
  ++w.failures;
}

}  // namespace scalestudy::http
