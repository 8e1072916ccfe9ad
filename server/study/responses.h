// Checking what a participant sends for a step: the JSON shape of each step kind's response and
// the client measurements. An error is kInvalidArgument, names the field as a JSON path
// ("response.value") and says what was expected; nothing is stored for a rejected request.
#ifndef SERVER_STUDY_RESPONSES_H_
#define SERVER_STUDY_RESPONSES_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "base/status.h"
#include "study/protocol.h"

namespace scalestudy::study {

// The ranges of the numbers a client sends (docs/api.md). Values outside are refused with the
// field named, before any conversion, so nothing wraps around when stored.
inline constexpr std::int64_t kMaxResponseTimeMs = 24LL * 60 * 60 * 1000;  // meta.rt_ms: one day
inline constexpr std::int64_t kMaxCounter = 1000000;  // meta counters, quiz attempt numbers
// The client measurements with a known meaning: counted events (integers in [0, kMaxCounter])
// and flags (booleans or null). Other meta fields are stored as sent.
inline constexpr const char* kMetaCounters[] = {"replays", "syncs", "plays_a", "reloads",
                                                "plays_b", "blurs", "focuses"};
inline constexpr const char* kMetaFlags[] = {"moved", "ended_a", "ended_b", "tap_to_play"};

// A query answer: the slider or soft-choice value as the learner's level index (SIGN CONVENTION
// of learner/feedback_model.h: positive prefers A, the left video), and the measurements.
struct QueryResponse {
  int level = 0;
  double value = 0.0;
  std::optional<std::int64_t> rt_ms;
  std::optional<double> slider_start;
  std::optional<bool> moved;
  std::optional<std::int64_t> replays;
  nlohmann::json meta = nlohmann::json::object();  // everything the client measured, as sent
};

// {"response": {"value": v}, "meta": {...}}: v on the block's epsilon grid in [-1, 1] (scale) or
// in {-1, 0, 1} (soft choice). meta: rt_ms a number in [0, kMaxResponseTimeMs] (rounded to whole
// milliseconds), slider_start a number in [-1, 1] or null, the counters and flags above.
base::StatusOr<QueryResponse> ParseQueryResponse(const nlohmann::json& body,
                                                 const FeedbackType& feedback);

// {"response": {"consent": true | false}}.
base::StatusOr<bool> ParseConsentResponse(const nlohmann::json& body);

struct QuizResponse {
  int attempt = 0;                     // 1, 2, ...: which attempt the client is sending
  std::map<std::string, int> answers;  // question id -> chosen option index
};
// {"response": {"attempt": n, "answers": {"<question id>": option index, ...}}}, every question
// answered; n an integer in [1, kMaxCounter].
base::StatusOr<QuizResponse> ParseQuizResponse(const nlohmann::json& body,
                                               const std::vector<QuizQuestion>& quiz);

// {"response": {"<field id>": value, ...}} for a preference form or post-survey: choice = one of
// the options (string), text = string of at most max_length characters (code points, as a
// browser's maxlength counts) that IsPlainText (multiline), number in [min, max], likert = integer
// 1 .. number of labels; required fields present, no unknown fields. An optional field may be
// absent, null or "".
base::StatusOr<nlohmann::json> ParseFormResponse(const nlohmann::json& body,
                                                 const std::vector<FormField>& fields);

// Whether `text` has no control character (U+0000 .. U+001F, U+007F), a text area's line
// breaks and tabs allowed when `multiline`: such characters would end up raw in the export's
// CSV files (a NUL makes them binary).
bool IsPlainText(const std::string& text, bool multiline);

// {"response": {"rating": 1 .. labels}}.
base::StatusOr<int> ParseRatingResponse(const nlohmann::json& body, int points);

// {"response": {}} for the instructions (an acknowledgement): an empty object, nothing else.
base::Status CheckAcknowledgement(const nlohmann::json& body);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_RESPONSES_H_
