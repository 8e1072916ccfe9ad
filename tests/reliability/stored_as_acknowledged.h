// What the reliability tests check after a fault: every answer the bots saw acknowledged is
// stored exactly once, and nothing else is. An answer that completed its step is checked against
// `steps`, a quiz attempt (wrong or right) against `quiz_attempts`, a query's answer against
// `answers` (or, for an attention check, `attention_checks`); every participant completed.
#ifndef TESTS_RELIABILITY_STORED_AS_ACKNOWLEDGED_H_
#define TESTS_RELIABILITY_STORED_AS_ACKNOWLEDGED_H_

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "bot/study_bot.h"
#include "store/database.h"

namespace scalestudy::testing {

struct AcknowledgedCounts {
  int answers = 0;        // acknowledged answers to queries (attention checks included)
  int quiz_attempts = 0;  // acknowledged quiz attempts
};

inline AcknowledgedCounts ExpectStoredExactlyAsAcknowledged(store::Database& db,
                                                            const std::vector<bot::BotRun>& runs) {
  std::set<std::string> completed_steps;
  std::set<std::pair<std::string, std::int64_t>> quiz_attempts;
  AcknowledgedCounts counts;
  for (const auto& run : runs) {
    EXPECT_TRUE(run.completed) << run.index << ": " << run.error;
    for (const auto& ack : run.acknowledged) {
      if (ack.completed_step) {
        EXPECT_TRUE(completed_steps.insert(ack.step).second) << "completed twice: " << ack.step;
      }
      if (ack.kind == "quiz") {
        EXPECT_TRUE(quiz_attempts.emplace(ack.step, ack.quiz_attempt).second)
            << "attempt acknowledged twice: " << ack.step << " " << ack.quiz_attempt;
      }
      counts.answers += ack.kind == "query";
    }
  }
  counts.quiz_attempts = static_cast<int>(quiz_attempts.size());
  auto count = [&](const std::string& sql) {
    auto s = db.Prepare(sql).value();
    EXPECT_TRUE(s.Step().value()) << sql;
    return s.ColumnInt(0);
  };
  // Stored exactly what was acknowledged: no acknowledged answer missing, none extra.
  std::set<std::string> stored_steps;
  auto steps = db.Prepare("SELECT public_id FROM steps WHERE answered_at IS NOT NULL").value();
  while (steps.Step().value()) stored_steps.insert(steps.ColumnText(0));
  EXPECT_EQ(stored_steps, completed_steps);
  std::set<std::pair<std::string, std::int64_t>> stored_attempts;
  auto attempts = db.Prepare(
                        "SELECT s.public_id, a.attempt FROM quiz_attempts a JOIN steps s ON s.id = "
                        "a.step_id")
                      .value();
  while (attempts.Step().value())
    stored_attempts.emplace(attempts.ColumnText(0), attempts.ColumnInt(1));
  EXPECT_EQ(stored_attempts, quiz_attempts);
  EXPECT_EQ(count("SELECT (SELECT COUNT(*) FROM answers) + (SELECT COUNT(*) FROM "
                  "attention_checks)"),
            counts.answers);
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants"), static_cast<std::int64_t>(runs.size()));
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants WHERE status = 'completed'"),
            static_cast<std::int64_t>(runs.size()));
  return counts;
}

}  // namespace scalestudy::testing

#endif  // TESTS_RELIABILITY_STORED_AS_ACKNOWLEDGED_H_
