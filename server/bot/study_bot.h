// Simulated participants playing a study over HTTP through the same JSON API as the pages
// (docs/api.md): each is a learner::SimulatedUser with a hidden w*, alpha* and sigma who answers
// every query by the paper's user model, and fills in the other steps validly. Used by
// `scalestudy bot`, the end-to-end tests and the load runs.
#ifndef SERVER_BOT_STUDY_BOT_H_
#define SERVER_BOT_STUDY_BOT_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "base/status.h"
#include "learner/trajectory_set.h"
#include "learner/types.h"

namespace scalestudy::bot {

struct BotOptions {
  std::string url;    // http://host:port
  std::string study;  // study id
  int participants = 1;
  int concurrency = 1;
  std::uint64_t seed = 1;
  double sigma = 0.1;  // the simulated users' noise
  // alpha* of each user, drawn uniformly from [alpha_min, 1]; or, when `alphas` is not empty,
  // alphas[i mod size] for participant i (the paper's grid of alpha*).
  double alpha_min = 0.25;
  std::vector<double> alphas = {};
  // Pause before each answer (0: answer without pause); a query is never answered sooner than
  // its min_answer_ms after it was received.
  int think_ms = 0;
  // Stop each participant after this many answered steps (-1: play to completion).
  int max_steps = -1;
  // Tries per request on connection failures, 503 and a proxy's 502 and 504 (the identical body
  // each time: the API is idempotent), waiting
  // 0.1, 0.2, 0.4, 0.8, then 1.6 s between tries; after a 429 the try waits the reply's
  // Retry-After (at most 60 s).
  int max_attempts = 5;
  // When set, replaces max_attempts: after `failed_tries` failed tries of one request, try again
  // while this returns true. Lets a caller tie the bots' patience to its own clock (e.g. "until
  // the server has been up again for a minute") instead of a count. Called from the bot threads.
  std::function<bool(int failed_tries)> keep_trying = nullptr;
  // More servers of the same study (replicas on one database): each participant's requests go
  // to `url` and these in turn, one request each, so that every request of a participant meets
  // another server than the one before. Empty: `url` only.
  std::vector<std::string> bounce_urls = {};
  // The study's preview key (the preview link's ?preview=): the bots register as previews.
  std::string preview_key = {};
};

// An answer the server acknowledged with 200, and where the server stores it.
struct Acknowledgement {
  std::string step;      // the step's id
  std::string kind;      // the step's kind
  int quiz_attempt = 0;  // for a quiz step: the attempt number sent (1, 2, ...)
  // True when the answer completed the step (a row of `steps` now answered); false for a wrong
  // quiz attempt, which is stored only in `quiz_attempts` while the step stays current.
  bool completed_step = true;
};

// One simulated participant's run.
struct BotRun {
  int index = 0;
  std::string token;
  learner::Vector w_true;
  double alpha = 1.0;
  bool completed = false;
  int steps = 0;                   // steps answered
  std::vector<std::string> kinds;  // kind of every step seen, in order (repeats: quiz retries)
  // The trajectory ids (A, B) of every query shown, in order (attention checks included).
  std::vector<std::pair<std::string, std::string>> queries;
  // Every answer the server acknowledged (200), in order.
  std::vector<Acknowledgement> acknowledged;
  std::string error;  // the first failure, if any
};

struct RouteLatencies {
  std::vector<double> ms;             // one per request
  double Percentile(double p) const;  // p in [0, 100]; 0 when empty
};

struct BotReport {
  std::vector<BotRun> runs;
  int completed = 0;
  std::map<std::string, int> errors;  // "status 409", "connection", ...
  // By route: create, step, answer/<step kind>, and answer/query/learning (the path that updates
  // the posterior and selects the next query) or answer/query/validation.
  std::map<std::string, RouteLatencies> latencies;
  double wall_seconds = 0.0;
};

// Plays `options.participants` participants, `options.concurrency` at a time. `set` is the
// study's trajectory set (the users need the features to answer).
BotReport RunBots(const BotOptions& options, const learner::TrajectorySet& set);

// The summary `scalestudy bot` prints.
std::string FormatReport(const BotReport& report);

}  // namespace scalestudy::bot

#endif  // SERVER_BOT_STUDY_BOT_H_
