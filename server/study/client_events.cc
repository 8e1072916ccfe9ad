#include "study/client_events.h"

#include <cctype>
#include <cmath>

namespace scalestudy::study {
namespace {

using nlohmann::json;

bool IsTabId(const std::string& tab) {
  if (tab.empty() || tab.size() > static_cast<size_t>(kMaxClientTabIdLength)) return false;
  for (char c : tab)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') return false;
  return true;
}

base::StatusOr<ClientEvent> ParseEvent(const json& e, const std::string& path) {
  if (!e.is_object()) return base::Status::InvalidArgument(path, "must be an object");
  for (const auto& [key, value] : e.items()) {
    if (key != "type" && key != "step" && key != "at" && key != "seq" && key != "detail")
      return base::Status::InvalidArgument(path + "." + key,
                                           "unknown field (type, step, at, seq, detail)");
  }
  ClientEvent out;
  if (!e.contains("type") || !e["type"].is_string())
    return base::Status::InvalidArgument(path + ".type", "must be a string");
  auto kind = ParseClientEventKind(e["type"].get<std::string>());
  if (!kind.ok()) return base::Status::InvalidArgument(path + ".type", kind.status().message());
  out.kind = *kind;
  if (e.contains("step") && !e["step"].is_null()) {
    if (!e["step"].is_string() || e["step"].get<std::string>().size() > 64)
      return base::Status::InvalidArgument(path + ".step", "must be a step id or null");
    out.step = e["step"].get<std::string>();
  }
  // Checked as a number before it is converted: 1e300 is refused, not stored as a time no export
  // can write; a fraction of a millisecond is rounded.
  if (!e.contains("at") || !e["at"].is_number() || !std::isfinite(e["at"].get<double>()) ||
      e["at"].get<double>() < 0 || e["at"].get<double>() > static_cast<double>(kMaxClientTimeMs))
    return base::Status::InvalidArgument(
        path + ".at", "must be the browser's time in milliseconds since 1970 (up to year 9999)");
  out.at_ms = std::llround(e["at"].get<double>());
  if (!e.contains("seq") || !e["seq"].is_number_integer() || e["seq"].get<std::int64_t>() < 1 ||
      e["seq"].get<std::int64_t>() > (std::int64_t{1} << 53))
    return base::Status::InvalidArgument(path + ".seq", "must be an integer from 1, per tab");
  out.seq = e["seq"].get<std::int64_t>();
  if (e.contains("detail")) {
    if (!e["detail"].is_object())
      return base::Status::InvalidArgument(path + ".detail", "must be an object");
    out.detail_json = e["detail"].dump();
    if (out.detail_json.size() > static_cast<size_t>(kMaxClientEventDetailBytes))
      return base::Status::InvalidArgument(
          path + ".detail",
          "at most " + std::to_string(kMaxClientEventDetailBytes) + " bytes of JSON");
  }
  return out;
}

}  // namespace

base::StatusOr<ClientEventBatch> ParseClientEvents(const json& body) {
  if (!body.is_object()) return base::Status::InvalidArgument("", "the body must be an object");
  ClientEventBatch batch;
  if (!body.contains("tab") || !body["tab"].is_string() || !IsTabId(body["tab"].get<std::string>()))
    return base::Status::InvalidArgument(
        "tab", "must be the tab's id: 1 to 64 letters, digits, '_' or '-'");
  batch.tab = body["tab"].get<std::string>();
  if (!body.contains("events") || !body["events"].is_array() || body["events"].empty() ||
      body["events"].size() > static_cast<size_t>(kMaxClientEventsPerBatch))
    return base::Status::InvalidArgument(
        "events",
        "must be an array of 1 to " + std::to_string(kMaxClientEventsPerBatch) + " events");
  for (size_t i = 0; i < body["events"].size(); ++i) {
    auto event = ParseEvent(body["events"][i], "events[" + std::to_string(i) + "]");
    if (!event.ok()) return event.status();
    batch.events.push_back(std::move(event).value());
  }
  return batch;
}

}  // namespace scalestudy::study
