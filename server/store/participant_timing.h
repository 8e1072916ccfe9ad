// How long a participant took, as SQL over a participants row aliased `p`, so that the export and
// the dashboard (study_results.h) measure it the same way. Times are the server's: steps.shown_at
// (first served) and steps.answered_at.
#ifndef SERVER_STORE_PARTICIPANT_TIMING_H_
#define SERVER_STORE_PARTICIPANT_TIMING_H_

#include <string>

namespace scalestudy::store {

// Seconds from registration to completion; NULL until completed.
inline constexpr char kSecondsToCompleteSql[] =
    "(CASE WHEN p.completed_at IS NULL THEN NULL ELSE round((julianday(p.completed_at) - "
    "julianday(p.created_at)) * 86400, 1) END)";

// Seconds per block, in the participant's block order, space separated ("61.2 48.0"): from its
// first question shown to its last question answered, for the blocks with an answered question.
inline constexpr char kBlockSecondsSql[] =
    "(SELECT group_concat(seconds, ' ') FROM (SELECT printf('%.1f', (julianday(MAX(b.answered_at)) "
    "- julianday(MIN(b.shown_at))) * 86400) AS seconds FROM steps b WHERE b.participant_id = p.id "
    "AND b.kind IN ('query', 'attention_check') GROUP BY b.block_position HAVING "
    "MAX(b.answered_at) IS NOT NULL ORDER BY b.block_position))";

// Milliseconds between a step first served and its answer received, by the server's clock, for
// a steps row aliased `s` and its answer row aliased `answer` (with received_at).
inline std::string ServerMsSql(const std::string& answer) {
  return "CAST(round((julianday(" + answer +
         ".received_at) - julianday(s.shown_at)) * 86400000) "
         "AS INTEGER)";
}

}  // namespace scalestudy::store

#endif  // SERVER_STORE_PARTICIPANT_TIMING_H_
