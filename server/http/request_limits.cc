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

void AddressRateLimiter::ForgetOld(Clock::time_point now) {
  if (now - last_sweep_ < window_) return;
  last_sweep_ = now;
  for (auto it = windows_.begin(); it != windows_.end();)
    it = now - it->second.start >= window_ ? windows_.erase(it) : std::next(it);
}

long AddressRateLimiter::RetryAfterSeconds(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  return RetryAfterLocked(address, now);
}

long AddressRateLimiter::RetryAfterLocked(const std::string& address, Clock::time_point now) {
  ForgetOld(now);
  auto it = windows_.find(address);
  if (limit_ <= 0 || it == windows_.end() || it->second.events < limit_) return 0;
  const auto left = it->second.start + window_ - now;
  if (left <= Clock::duration::zero()) return 0;
  return std::chrono::duration_cast<std::chrono::seconds>(left).count() + 1;
}

void AddressRateLimiter::Record(const std::string& address, Clock::time_point now) {
  if (limit_ <= 0) return;
  std::lock_guard lock(mutex_);
  RecordLocked(address, now);
}

void AddressRateLimiter::RecordLocked(const std::string& address, Clock::time_point now) {
  Window& w = windows_[address];
  if (w.events == 0 || now - w.start >= window_) w = Window{now, 0};
  ++w.events;
}

long AddressRateLimiter::Acquire(const std::string& address, Clock::time_point now) {
  if (limit_ <= 0) return 0;
  std::lock_guard lock(mutex_);
  if (const long wait = RetryAfterLocked(address, now); wait > 0) return wait;
  RecordLocked(address, now);
  return 0;
}

}  // namespace scalestudy::http
