#include "study/responses.h"

#include <cmath>

#include "learner/slider_scale.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

// The body's top level: an object with "response" (and for queries "meta"), nothing else, whose
// "response" is an object with only the `keys` given (any keys when empty).
base::Status CheckResponse(const json& body, bool allow_meta,
                           std::initializer_list<const char*> keys) {
  if (!body.is_object()) return base::Status::InvalidArgument("", "the body must be a JSON object");
  for (const auto& [key, _] : body.items()) {
    if (key != "response" && !(allow_meta && key == "meta"))
      return base::Status::InvalidArgument(key,
                                           std::string("unknown field (expected \"response\"") +
                                               (allow_meta ? " and \"meta\")" : ")"));
  }
  if (!body.contains("response")) return base::Status::InvalidArgument("response", "missing");
  const json& response = body["response"];
  if (!response.is_object())
    return base::Status::InvalidArgument("response", "expected an object {...}");
  if (keys.size() == 0) return base::Status::Ok();
  for (const auto& [key, _] : response.items()) {
    bool known = false;
    std::string list;
    for (const char* k : keys) {
      known |= key == k;
      list += std::string(list.empty() ? "\"" : ", \"") + k + "\"";
    }
    if (!known)
      return base::Status::InvalidArgument("response." + key,
                                           "unknown field (expected " + list + ")");
  }
  return base::Status::Ok();
}

bool IsInteger(const json& v) {
  return v.is_number_integer() ||
         (v.is_number_float() && std::isfinite(v.get<double>()) &&
          v.get<double>() == std::floor(v.get<double>()) && std::abs(v.get<double>()) < 1e15);
}

// An integer in [lo, hi], whatever JSON number type holds it (hi well inside int64).
bool IsIntegerIn(const json& v, std::int64_t lo, std::int64_t hi) {
  if (!IsInteger(v)) return false;
  const double d = v.get<double>();  // exact for |v| < 2^53, and huge values stay huge
  return d >= static_cast<double>(lo) && d <= static_cast<double>(hi);
}

}  // namespace

bool IsPlainText(const std::string& text, bool multiline) {
  for (unsigned char c : text) {
    const bool line_break = c == '\n' || c == '\r' || c == '\t';
    if ((c < 0x20 || c == 0x7f) && !(multiline && line_break)) return false;
  }
  return true;
}

namespace {

// Unicode code points of valid UTF-8 text (the server refuses invalid UTF-8 before parsing).
size_t CodePoints(const std::string& text) {
  size_t n = 0;
  for (unsigned char c : text) n += (c & 0xC0) != 0x80;
  return n;
}

base::Status CheckObject(const json& v, const std::string& field) {
  if (!v.is_object()) return base::Status::InvalidArgument(field, "expected an object {...}");
  return base::Status::Ok();
}

// An answer's "meta" object (docs/api.md) into `out`: the response time, where the slider
// started, the page's flags and counters, each checked.
base::Status ParseAnswerMeta(const json& meta, QueryResponse& out) {
  if (base::Status e = CheckObject(meta, "meta"); !e.ok()) return e;
  out.meta = meta;
  if (meta.contains("rt_ms")) {
    const json& v = meta["rt_ms"];
    if (!v.is_number() || !(v.get<double>() >= 0) ||
        !(v.get<double>() <= static_cast<double>(kMaxResponseTimeMs)))
      return base::Status::InvalidArgument("meta.rt_ms",
                                           "expected a number of milliseconds in [0, " +
                                               std::to_string(kMaxResponseTimeMs) + "] (one day)");
    out.rt_ms = std::llround(v.get<double>());
  }
  if (meta.contains("slider_start") && !meta["slider_start"].is_null()) {
    const json& v = meta["slider_start"];
    if (!v.is_number() || !(v.get<double>() >= -1) || !(v.get<double>() <= 1))
      return base::Status::InvalidArgument("meta.slider_start",
                                           "expected a number in [-1, 1] (or null)");
    out.slider_start = v.get<double>();
  }
  for (const char* flag : kMetaFlags) {
    if (meta.contains(flag) && !meta[flag].is_null() && !meta[flag].is_boolean())
      return base::Status::InvalidArgument(std::string("meta.") + flag,
                                           "expected true, false or null");
  }
  if (meta.contains("moved") && meta["moved"].is_boolean()) out.moved = meta["moved"].get<bool>();
  for (const char* counter : kMetaCounters) {
    if (meta.contains(counter) && !IsIntegerIn(meta[counter], 0, kMaxCounter))
      return base::Status::InvalidArgument(
          std::string("meta.") + counter,
          "expected an integer in [0, " + std::to_string(kMaxCounter) + "]");
  }
  if (meta.contains("replays"))
    out.replays = static_cast<std::int64_t>(meta["replays"].get<double>());
  return base::Status::Ok();
}

}  // namespace

base::StatusOr<QueryResponse> ParseQueryResponse(const json& body, const FeedbackType& feedback) {
  if (base::Status e = CheckResponse(body, true, {"value"}); !e.ok()) return e;
  const json& response = body["response"];
  if (!response.contains("value"))
    return base::Status::InvalidArgument("response.value", "missing");
  const json& value = response["value"];
  if (!value.is_number() || !std::isfinite(value.get<double>()))
    return base::Status::InvalidArgument("response.value", "expected a number");
  QueryResponse out;
  out.value = value.get<double>();
  const auto scale = learner::SliderScale::Scale(feedback.epsilon);
  if (feedback.kind == FeedbackKind::kSoftChoice) {
    if (out.value != -1.0 && out.value != 0.0 && out.value != 1.0)
      return base::Status::InvalidArgument("response.value",
                                           "a soft choice is -1 (B), 0 (about equal) or 1 (A)");
  } else if (out.value < -1.0 || out.value > 1.0) {
    return base::Status::InvalidArgument("response.value", "must be within [-1, 1]");
  }
  out.level = scale.LevelIndexOf(out.value);
  if (out.level < 0) {
    return base::Status::InvalidArgument("response.value",
                                         "must be on the slider's grid: -1 + k * " +
                                             json(feedback.epsilon).dump() + " for an integer k");
  }
  out.value = std::round(scale.Level(out.level) * 1e9) / 1e9;  // 0.3, not 0.30000000000000004
  if (body.contains("meta"))
    if (base::Status e = ParseAnswerMeta(body["meta"], out); !e.ok()) return e;
  return out;
}

base::StatusOr<bool> ParseConsentResponse(const json& body) {
  if (base::Status e = CheckResponse(body, false, {"consent"}); !e.ok()) return e;
  const json& response = body["response"];
  if (!response.contains("consent") || !response["consent"].is_boolean())
    return base::Status::InvalidArgument("response.consent",
                                         "expected true (I agree) or false (I do not agree)");
  return response["consent"].get<bool>();
}

base::StatusOr<QuizResponse> ParseQuizResponse(const json& body,
                                               const std::vector<QuizQuestion>& quiz) {
  if (base::Status e = CheckResponse(body, false, {"attempt", "answers"}); !e.ok()) return e;
  const json& response = body["response"];
  QuizResponse out;
  if (!response.contains("attempt") || !IsIntegerIn(response["attempt"], 1, kMaxCounter))
    return base::Status::InvalidArgument(
        "response.attempt",
        "expected the attempt number, an integer in [1, " + std::to_string(kMaxCounter) + "]");
  out.attempt = static_cast<int>(response["attempt"].get<double>());
  if (!response.contains("answers"))
    return base::Status::InvalidArgument("response.answers", "missing");
  const json& answers = response["answers"];
  if (base::Status e = CheckObject(answers, "response.answers"); !e.ok()) return e;
  for (const auto& [key, value] : answers.items()) {
    const QuizQuestion* question = nullptr;
    for (const auto& q : quiz)
      if (q.id == key) question = &q;
    const std::string field = "response.answers." + key;
    if (question == nullptr)
      return base::Status::InvalidArgument(field, "not a question of this quiz");
    if (!IsInteger(value) || value.get<double>() < 0 ||
        value.get<double>() >= static_cast<double>(question->options.size()))
      return base::Status::InvalidArgument(field, "expected the index of the chosen option, 0 .. " +
                                                      std::to_string(question->options.size() - 1));
    out.answers[key] = static_cast<int>(value.get<double>());
  }
  for (const auto& q : quiz)
    if (!out.answers.count(q.id))
      return base::Status::InvalidArgument("response.answers." + q.id, "not answered");
  return out;
}

base::StatusOr<json> ParseFormResponse(const json& body, const std::vector<FormField>& fields) {
  if (base::Status e = CheckResponse(body, false, {}); !e.ok()) return e;
  const json& response = body["response"];
  for (const auto& [key, _] : response.items()) {
    bool known = false;
    for (const auto& f : fields) known |= f.id == key;
    if (!known) return base::Status::InvalidArgument("response." + key, "not a field of this form");
  }
  json out = json::object();
  for (const auto& f : fields) {
    const std::string field = "response." + f.id;
    if (!response.contains(f.id) || response[f.id].is_null() ||
        (response[f.id].is_string() && response[f.id].get<std::string>().empty())) {
      if (f.required) return base::Status::InvalidArgument(field, "required");
      continue;
    }
    const json& v = response[f.id];
    switch (f.type) {
      case FormFieldType::kChoice: {
        bool ok = false;
        if (v.is_string())
          for (const auto& option : f.options) ok |= option == v.get<std::string>();
        if (!ok)
          return base::Status::InvalidArgument(field, "expected one of the options (as a string)");
        break;
      }
      case FormFieldType::kText:
        if (!v.is_string()) return base::Status::InvalidArgument(field, "expected a string");
        if (!IsPlainText(v.get<std::string>(), /*multiline=*/true))
          return base::Status::InvalidArgument(
              field, "has a control character (only line breaks and tabs are taken)");
        if (CodePoints(v.get<std::string>()) > static_cast<size_t>(f.max_length))
          return base::Status::InvalidArgument(
              field, "longer than " + std::to_string(f.max_length) + " characters");
        break;
      case FormFieldType::kNumber:
        if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < f.min ||
            v.get<double>() > f.max)
          return base::Status::InvalidArgument(
              field,
              "expected a number in [" + json(f.min).dump() + ", " + json(f.max).dump() + "]");
        break;
      case FormFieldType::kLikert:
        if (!IsInteger(v) || v.get<double>() < 1 ||
            v.get<double>() > static_cast<double>(f.options.size()))
          return base::Status::InvalidArgument(
              field, "expected an integer 1 .. " + std::to_string(f.options.size()));
        break;
    }
    out[f.id] = v;
  }
  return out;
}

base::StatusOr<int> ParseRatingResponse(const json& body, int points) {
  if (base::Status e = CheckResponse(body, false, {"rating"}); !e.ok()) return e;
  const json& response = body["response"];
  if (!response.contains("rating") || !IsInteger(response["rating"]) ||
      response["rating"].get<double>() < 1 || response["rating"].get<double>() > points)
    return base::Status::InvalidArgument("response.rating",
                                         "expected an integer 1 .. " + std::to_string(points));
  return static_cast<int>(response["rating"].get<double>());
}

base::Status CheckAcknowledgement(const json& body) {
  if (base::Status e = CheckResponse(body, false, {}); !e.ok()) return e;
  for (const auto& [key, _] : body["response"].items())
    return base::Status::InvalidArgument("response." + key,
                                         "unknown field (the instructions take {})");
  return base::Status::Ok();
}

}  // namespace scalestudy::study
