// What the participant's page reports besides its answers (docs/api.md, "Client events"): a batch
// {"tab": id, "events": [{"type", "step", "at", "seq", "detail"}, ...]} sent with
// navigator.sendBeacon or fetch. Checked here, field by field; stored in client_events, once per
// (tab, seq), so a batch sent twice is stored once.
#ifndef SERVER_STUDY_CLIENT_EVENTS_H_
#define SERVER_STUDY_CLIENT_EVENTS_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::study {

inline constexpr int kMaxClientEventsPerBatch = 50;
inline constexpr int kMaxClientEventsPerParticipant = 5000;
inline constexpr int kMaxClientEventDetailBytes = 1000;  // serialised JSON
inline constexpr int kMaxClientTabIdLength = 64;
// The latest browser time taken: 9999-12-31T23:59:59.999Z, the last the export can write as a
// time (client_events.csv's client_time).
inline constexpr std::int64_t kMaxClientTimeMs = 253402300799999;

struct ClientEvent {
  ClientEventKind kind = ClientEventKind::kVisibility;
  std::optional<std::string> step;  // the step's public id, as the API gives it
  std::int64_t at_ms = 0;  // the browser's clock: whole milliseconds since 1970 (Date.now())
  std::int64_t seq = 0;    // 1, 2, ... within the tab
  std::string detail_json = "{}";  // a JSON object
};

struct ClientEventBatch {
  std::string tab;  // the browser tab's random id: [A-Za-z0-9_-]{1,64}
  std::vector<ClientEvent> events;
};

// The batch in `body`, or kInvalidArgument naming the field ("events[2].type").
base::StatusOr<ClientEventBatch> ParseClientEvents(const nlohmann::json& body);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_CLIENT_EVENTS_H_
