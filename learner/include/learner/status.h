// Error values that cross module boundaries (no exceptions in the learner API).
#ifndef LEARNER_STATUS_H_
#define LEARNER_STATUS_H_

#include <cassert>
#include <cstdlib>
#include <string>
#include <utility>
#include <variant>

namespace learner {

// Either OK or an error with a human-readable message that names what was wrong.
class Status {
 public:
  Status() = default;  // OK
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message), true); }

  bool ok() const { return !is_error_; }
  const std::string& message() const { return message_; }

 private:
  Status(std::string message, bool is_error) : message_(std::move(message)), is_error_(is_error) {}
  std::string message_;
  bool is_error_ = false;
};

// A value of type T, or the error Status that prevented computing it.
// value() on an error aborts: callers must check ok() first.
template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : state_(std::move(value)) {}        // NOLINT: implicit by design
  StatusOr(Status status) : state_(std::move(status)) {  // NOLINT: implicit by design
    if (std::get<Status>(state_).ok()) std::abort();     // an OK status carries no value
  }

  bool ok() const { return std::holds_alternative<T>(state_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(state_); }

  const T& value() const& { return Checked(); }
  T& value() & { return Checked(); }
  T&& value() && { return std::move(Checked()); }
  const T& operator*() const& { return Checked(); }
  T& operator*() & { return Checked(); }
  const T* operator->() const { return &Checked(); }
  T* operator->() { return &Checked(); }

 private:
  T& Checked() const {
    if (!ok()) std::abort();
    return const_cast<T&>(std::get<T>(state_));
  }
  std::variant<T, Status> state_;
};

}  // namespace learner

#endif  // LEARNER_STATUS_H_
