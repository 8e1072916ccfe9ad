// Error values that cross module boundaries: the learner, the store, the study engine and the
// HTTP layer share them (no exception crosses a public API). A status is OK or an error with a
// code that says what kind of failure it is, a message for people, and, for a caller's mistake,
// the field it concerns; server/http/api_error.h is the one place that turns codes into HTTP.
#ifndef BASE_STATUS_H_
#define BASE_STATUS_H_

#include <any>
#include <cstdlib>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace scalestudy::base {

enum class StatusCode {
  kOk,
  kInvalidArgument,   // the caller sent something malformed or out of range (field names it)
  kNotFound,          // what the caller named does not exist (field names which)
  kPermissionDenied,  // it exists, but this caller may not do that
  kConflict,          // the request does not fit the current state (e.g. not the current step)
  kTooManyRequests,   // the caller must slow down
  kUnavailable,       // a dependency failed (storage); trying again later may succeed
  kInternal,          // a bug or an unexpected failure; nothing the caller can fix
};

// "ok", "invalid_argument", "not_found", ...
std::string_view ToString(StatusCode code);

// [[nodiscard]], as is StatusOr: a result nobody looked at is a failure nobody handled. A
// best-effort call whose failure changes nothing the caller could do (a rollback after a failed
// commit) says so with IgnoreError().
class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  static Status Ok() { return Status(); }
  // A failure with no more specific code (kInternal): what the learner and the store report
  // when a computation or a SQLite call fails.
  static Status Error(std::string message) {
    return Status(StatusCode::kInternal, {}, std::move(message));
  }
  static Status InvalidArgument(std::string field, std::string message) {
    return Status(StatusCode::kInvalidArgument, std::move(field), std::move(message));
  }
  static Status NotFound(std::string field, std::string message) {
    return Status(StatusCode::kNotFound, std::move(field), std::move(message));
  }
  static Status PermissionDenied(std::string field, std::string message) {
    return Status(StatusCode::kPermissionDenied, std::move(field), std::move(message));
  }
  static Status Conflict(std::string field, std::string message) {
    return Status(StatusCode::kConflict, std::move(field), std::move(message));
  }
  static Status TooManyRequests(std::string field, std::string message) {
    return Status(StatusCode::kTooManyRequests, std::move(field), std::move(message));
  }
  static Status Unavailable(std::string message) {
    return Status(StatusCode::kUnavailable, {}, std::move(message));
  }
  static Status Internal(std::string message) {
    return Status(StatusCode::kInternal, {}, std::move(message));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  void IgnoreError() const {}
  StatusCode code() const { return code_; }
  // The request field the error concerns, as a JSON path ("response.value"); "" when none.
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

  // Structured detail for the caller, a value of a type that the layer reading it knows (the
  // engine's CurrentStepDetail, which the HTTP layer adds to the error body). Null when the
  // status has none, or detail of another type.
  // Not on a temporary (StatusOr::status() returns a copy): the pointer would dangle.
  template <typename Detail>
  const Detail* detail() const& {
    return std::any_cast<Detail>(&detail_);
  }
  template <typename Detail>
  const Detail* detail() const&& = delete;
  template <typename Detail>
  Status WithDetail(Detail detail) && {
    detail_ = std::move(detail);
    return std::move(*this);
  }

 private:
  Status(StatusCode code, std::string field, std::string message)
      : code_(code), field_(std::move(field)), message_(std::move(message)) {
    if (code_ == StatusCode::kOk) std::abort();  // an error needs a code
  }
  StatusCode code_ = StatusCode::kOk;
  std::string field_;
  std::string message_;
  std::any detail_;
};

// A value of type T, or the error Status that prevented computing it.
// value() on an error aborts: callers must check ok() first.
template <typename T>
class [[nodiscard]] StatusOr {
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

}  // namespace scalestudy::base

#endif  // BASE_STATUS_H_
