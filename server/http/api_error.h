// The JSON API's replies: the one place that maps a base::Status code to an HTTP status and
// builds the error body {"error": {"field", "message"}} (docs/api.md, "Errors"), with the
// status's detail (e.g. a conflict's {"current": step}) merged into the body.
#ifndef SERVER_HTTP_API_ERROR_H_
#define SERVER_HTTP_API_ERROR_H_

#include <nlohmann/json.hpp>
#include <string>

#include "base/status.h"
#include "http/message.h"

namespace scalestudy::http {

// kInvalidArgument 422, kNotFound 404, kPermissionDenied 403, kConflict 409,
// kTooManyRequests 429, kUnavailable 503, kInternal 500 (kOk 200).
int HttpStatusOf(base::StatusCode code);

// A JSON reply that no cache keeps.
void SendJson(Response& res, int status, const nlohmann::json& body);
// The error reply of `error` (not OK): its HTTP status, field, message and detail.
void SendStatus(Response& res, const base::Status& error);
// A 429 (kTooManyRequests) with Retry-After: "<what>; try again in <seconds> s".
void SendTooManyRequests(Response& res, const std::string& field, const std::string& what,
                         long retry_after_seconds);
// An error of the HTTP layer itself (400 malformed body, 401 no credential, ...), in the same
// shape.
void SendError(Response& res, int status, const std::string& field, const std::string& message);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_API_ERROR_H_
