// The paper's simulation protocol (section 5): many simulated users, each learned with every
// (feedback type, query strategy) condition, measures aggregated per iteration.
#ifndef SERVER_CLI_SIMULATION_EXPERIMENT_H_
#define SERVER_CLI_SIMULATION_EXPERIMENT_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "learner/learning_run.h"
#include "learner/query_selection.h"
#include "learner/sigma_prior.h"
#include "learner/trajectory_set.h"

namespace scalestudy {

struct FeedbackCondition {
  std::string name;  // "scale", "soft_choice", "strict"
  double epsilon;    // 0.1 (or --epsilon), 1, 2
};

struct SimulationSpec {
  std::vector<FeedbackCondition> feedback;
  std::vector<learner::QueryStrategy> algorithms;
  int users = 10;                                       // U hidden w*, uniform on the sphere
  std::vector<double> alphas = {0.25, 0.5, 0.75, 1.0};  // each user is run with every alpha*
  double sigma = 0.1;                                   // the users' answer noise
  // The learner's model: sigma fixed at learner_sigma (default: the users' sigma), or learned
  // with a log-uniform prior (learned_sigma); at most one of the two.
  std::optional<double> learner_sigma;
  std::optional<learner::SigmaPrior> learned_sigma;
  int iterations = 20;              // K
  learner::SamplerOptions sampler;  // M = sampler.num_samples
  int validation_queries = 20;      // V random pairs, answered with epsilon = 0.1
  double validation_epsilon = 0.1;
  std::uint64_t seed = 1;
  int threads = 1;

  // kInvalidArgument naming the field (as `simulate`'s option: "users", "alphas", ...), or OK.
  base::Status Validate() const;
};

struct Summary {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation over runs (n - 1)
};

struct IterationSummary {
  int k = 0;
  Summary alignment, relative_reward, log_likelihood, acceptance_rate;
  Summary sigma;  // the posterior mean of sigma (learned), or the fixed sigma
};

struct ConditionResult {
  FeedbackCondition feedback;
  learner::QueryStrategy algorithm;
  int runs = 0;
  std::vector<IterationSummary> iterations;  // k = 0 .. K
};

struct SimulationResult {
  std::vector<ConditionResult> conditions;  // feedback-major, in spec order
  double wall_time_seconds = 0.0;
};

// Runs users x alphas x feedback x algorithms learning runs on `threads` threads. Every run is
// seeded from (seed, user, alpha) only, so conditions are paired (same w*, validation set and
// user noise stream) and the result does not depend on `threads`. `progress(done, total)` is
// called from worker threads after each run (may be empty).
base::StatusOr<SimulationResult> RunSimulation(const learner::TrajectorySet& set,
                                               const SimulationSpec& spec,
                                               const std::function<void(int, int)>& progress = {});

}  // namespace scalestudy

#endif  // SERVER_CLI_SIMULATION_EXPERIMENT_H_
