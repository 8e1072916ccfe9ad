// How long a participant took, as SQL over a participants row aliased `p`, so that the export and
// the dashboard (study_results.h) measure it the same way, on either backend and to the same
// digit (integer milliseconds, then integer rounding). Times are the server's: steps.shown_at
// (first served) and steps.answered_at.
#ifndef SERVER_STORE_PARTICIPANT_TIMING_H_
#define SERVER_STORE_PARTICIPANT_TIMING_H_

#include <string>
#include <vector>

#include "store/sql_dialect.h"

namespace scalestudy::store {

// Non-negative milliseconds `ms` in tenths of a second, rounded half up (an integer).
inline std::string TenthsOfMs(const std::string& ms) { return "((" + ms + " + 50) / 100)"; }

// Seconds from registration to completion, to 0.1 s; NULL until completed.
inline std::string SecondsToCompleteSql(const SqlDialect& sql) {
  return "(CASE WHEN p.completed_at IS NULL THEN NULL ELSE " +
         TenthsOfMs(sql.MillisecondsBetween("p.created_at", "p.completed_at")) + " / 10.0 END)";
}

// `words` as an SQL list of text literals ("'query', 'attention_check'"); "NULL" when empty.
inline std::string SqlTextList(const std::vector<std::string>& words) {
  std::string list;
  for (const std::string& word : words) {
    list += (list.empty() ? "'" : ", '");
    for (char c : word) list += c == '\'' ? std::string("''") : std::string(1, c);
    list += "'";
  }
  return list.empty() ? "NULL" : list;
}

// Seconds per block, in the participant's block order, space separated ("61.2 48.0"): from its
// first question shown to its last question answered (the steps of the kinds `questions`:
// StepKinds::block_questions), for the blocks with an answered question.
inline std::string BlockSecondsSql(const SqlDialect& sql,
                                   const std::vector<std::string>& questions) {
  const std::string tenths =
      TenthsOfMs(sql.MillisecondsBetween("MIN(b.shown_at)", "MAX(b.answered_at)"));
  return "(SELECT " + sql.GroupConcat("seconds", "' '", "position") +
         " FROM (SELECT b.block_position AS position, CAST(" + tenths +
         " / 10 AS TEXT) || '.' || "
         "CAST(" +
         tenths +
         " % 10 AS TEXT) AS seconds FROM steps b WHERE b.participant_id = p.id "
         "AND b.kind IN (" +
         SqlTextList(questions) +
         ") GROUP BY b.block_position HAVING "
         "MAX(b.answered_at) IS NOT NULL ORDER BY b.block_position) AS blocks)";
}

// Milliseconds between a step first served and its answer received, by the server's clock, for
// a steps row aliased `s` and its answer row aliased `answer` (with received_at).
inline std::string ServerMsSql(const SqlDialect& sql, const std::string& answer) {
  return sql.MillisecondsBetween("s.shown_at", answer + ".received_at");
}

}  // namespace scalestudy::store

#endif  // SERVER_STORE_PARTICIPANT_TIMING_H_
