// Times as the database stores them: UTC ISO 8601 text with milliseconds,
// "2026-12-16T15:57:18.123Z" (SQLite's strftime('%Y-%m-%dT%H:%M:%fZ', 'now')).
#ifndef SERVER_STUDY_UTC_TIME_H_
#define SERVER_STUDY_UTC_TIME_H_

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace scalestudy::study {

using WallClock = std::chrono::system_clock;

// `t` as "YYYY-MM-DDTHH:MM:SS.mmmZ" (milliseconds truncated).
std::string UtcTimestamp(WallClock::time_point t);

// The inverse of UtcTimestamp (the fraction may have 0 to 9 digits); nullopt for any other text.
std::optional<WallClock::time_point> ParseUtcTimestamp(std::string_view text);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_UTC_TIME_H_
