// The request bodies all connections may hold in memory at once, in bytes: a connection asks for
// its body's size before reading it and waits, reading nothing, while others hold the rest. So a
// thousand concurrent uploads cost a bounded amount of memory; the waiting bytes stay in the
// kernel's socket buffers. Thread-safe; waiters are served in arrival order.
#ifndef SERVER_HTTP_BODY_BUDGET_H_
#define SERVER_HTTP_BODY_BUDGET_H_

#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <utility>

namespace scalestudy::http {

class BodyBudget {
 public:
  explicit BodyBudget(std::size_t bytes) : free_(bytes) {}

  // Reserves `bytes` (at most the whole budget) and calls `granted`: at once, on this thread, when
  // they are free and nobody waits; else later, on the thread of the Release() that frees them.
  void Acquire(std::size_t bytes, std::function<void()> granted);
  void Release(std::size_t bytes);

 private:
  std::mutex mutex_;
  std::size_t free_;
  std::deque<std::pair<std::size_t, std::function<void()>>> waiting_;
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_BODY_BUDGET_H_
