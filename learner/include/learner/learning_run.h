// One simulated learning run: a simulated user answers K actively chosen queries (paper
// section 5), and the learning measures are recorded after each answer.
#ifndef LEARNER_LEARNING_RUN_H_
#define LEARNER_LEARNING_RUN_H_

#include <span>
#include <vector>

#include "base/status.h"
#include "learner/alpha_prior.h"
#include "learner/answer.h"
#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/rng.h"
#include "learner/simulated_user.h"
#include "learner/trajectory_set.h"

namespace scalestudy::learner {

struct LearningRunConfig {
  int iterations = 20;  // K
  SamplerOptions sampler;
};

// Measures after k answers (k = 0 is the prior).
struct IterationMetrics {
  int k = 0;
  double alignment = 0.0;        // of the posterior-mean w with w*
  double relative_reward = 0.0;  // see metrics.h
  double log_likelihood = 0.0;   // of `validation` under the posterior
  double acceptance_rate = 1.0;  // of the sampler that produced the posterior
  double query_score = 0.0;      // score of the query answered at step k (0 for k = 0)
  double sigma = 0.0;            // E[sigma | D] when the model learns sigma, else its sigma
};

// Runs K iterations of: select a query with `selector`, let `user` answer it on `model`'s scale,
// update the posterior (warm-started). `validation` (answered on `validation_model`'s scale) is
// scored after each step. Deterministic for a given Rng state. Returns K + 1 entries.
base::StatusOr<std::vector<IterationMetrics>> RunLearning(
    const TrajectorySet& set, const FeedbackModel& model, const QuerySelector& selector,
    const SimulatedUser& user, const FeedbackModel& validation_model,
    std::span<const Answer> validation, const LearningRunConfig& config, Rng& rng);

}  // namespace scalestudy::learner

#endif  // LEARNER_LEARNING_RUN_H_
