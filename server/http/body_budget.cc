#include "http/body_budget.h"

#include <vector>

namespace scalestudy::http {

void BodyBudget::Acquire(std::size_t bytes, std::function<void()> granted) {
  {
    std::lock_guard lock(mutex_);
    if (!waiting_.empty() || free_ < bytes) {
      waiting_.emplace_back(bytes, std::move(granted));
      return;
    }
    free_ -= bytes;
  }
  granted();
}

void BodyBudget::Release(std::size_t bytes) {
  std::vector<std::function<void()>> granted;
  {
    std::lock_guard lock(mutex_);
    free_ += bytes;
    while (!waiting_.empty() && waiting_.front().first <= free_) {
      free_ -= waiting_.front().first;
      granted.push_back(std::move(waiting_.front().second));
      waiting_.pop_front();
    }
  }
  for (auto& call : granted) call();
}

}  // namespace scalestudy::http
