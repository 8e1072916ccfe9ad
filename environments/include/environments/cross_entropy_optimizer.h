// A seeded derivative-free maximiser over a box: the cross-entropy method.
//
// Chosen for trajectory optimisation because reward = w . phi(controls) is not smooth in the
// controls (the final-lane features are step functions, proximity_max is a max), so gradient
// methods stall on its plateaus; the cross-entropy method only ranks samples, is global enough
// for 10 dimensions, and is deterministic for a seed.
#ifndef ENVIRONMENTS_CROSS_ENTROPY_OPTIMIZER_H_
#define ENVIRONMENTS_CROSS_ENTROPY_OPTIMIZER_H_

#include <functional>

#include "learner/rng.h"
#include "learner/types.h"

namespace scalestudy::environments {

struct CrossEntropyOptions {
  int population = 64;  // samples per iteration
  int elites = 8;       // best samples that refit the Gaussian
  int iterations = 40;
  double initial_std = 0.6;  // per coordinate, in box units
  double smoothing = 0.7;    // weight of the new fit against the old mean and std
};

struct OptimizationResult {
  learner::Vector x;
  double value = 0.0;
};

// Maximises f over [lower, upper]^dimension: a diagonal Gaussian, started at the box centre,
// is refit to the elite samples each iteration; samples are clamped to the box. Returns the best
// point ever evaluated.
OptimizationResult MaximizeCrossEntropy(const std::function<double(const learner::Vector&)>& f,
                                        int dimension, double lower, double upper,
                                        const CrossEntropyOptions& options, learner::Rng& rng);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_CROSS_ENTROPY_OPTIMIZER_H_
