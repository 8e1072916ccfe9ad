#include "http/api_error.h"

#include "study/current_step_detail.h"

namespace scalestudy::http {

int HttpStatusOf(base::StatusCode code) {
  switch (code) {
    case base::StatusCode::kOk:
      return 200;
    case base::StatusCode::kInvalidArgument:
      return 422;
    case base::StatusCode::kNotFound:
      return 404;
    case base::StatusCode::kPermissionDenied:
      return 403;
    case base::StatusCode::kConflict:
      return 409;
    case base::StatusCode::kTooManyRequests:
      return 429;
    case base::StatusCode::kUnavailable:
      return 503;
    case base::StatusCode::kInternal:
      return 500;
  }
  return 500;
}

void SendJson(Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.SetHeader("Cache-Control", "no-store");
  res.SetContent(body.dump(), "application/json");
}

void SendStatus(Response& res, const base::Status& error) {
  const int status = HttpStatusOf(error.code());
  const auto* current = error.detail<study::CurrentStepDetail>();
  if (current == nullptr) return SendError(res, status, error.field(), error.message());
  // A conflict's current step beside "error".
  SendJson(res, status,
           {{"error", {{"field", error.field()}, {"message", error.message()}}},
            {"current", current->current}});
}

void SendTooManyRequests(Response& res, const std::string& field, const std::string& what,
                         long retry_after_seconds) {
  res.SetHeader("Retry-After", std::to_string(retry_after_seconds));
  SendStatus(res,
             base::Status::TooManyRequests(
                 field, what + "; try again in " + std::to_string(retry_after_seconds) + " s"));
}

void SendError(Response& res, int status, const std::string& field, const std::string& message) {
  res.status = status;
  res.SetHeader("Cache-Control", "no-store");
  res.SetContent(ErrorBody(field, message), "application/json");
}

}  // namespace scalestudy::http
