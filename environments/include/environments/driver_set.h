// Generating a driver trajectory set as the paper does: draw random weights, optimise the
// controls for each, drop near-duplicates, keep N.
#ifndef ENVIRONMENTS_DRIVER_SET_H_
#define ENVIRONMENTS_DRIVER_SET_H_

#include <cstdint>
#include <vector>

#include "base/status.h"
#include "environments/cross_entropy_optimizer.h"
#include "environments/driver.h"
#include "learner/trajectory_set.h"

namespace scalestudy::environments {

struct DriverSetOptions {
  int size = 200;  // N trajectories kept
  std::uint64_t seed = 1;
  DriverVariant variant = DriverVariant::kExtended;
  // A candidate is a near-duplicate when every feature is within this of an accepted one's.
  double duplicate_tolerance = 0.02;
  int max_candidates_per_trajectory = 20;  // give up after size * this candidates
  CrossEntropyOptions optimizer;
};

struct DriverSet {
  learner::TrajectorySet features;  // N x d, ids d000, d001, ...
  learner::Matrix controls;         // N x 10
  learner::Matrix weights;          // N x d: the weights each trajectory was optimised for
  std::vector<std::vector<DriverStep>> rollouts;  // N x kSteps states, for rendering
};

// Deterministic for the options. An error if N distinct trajectories cannot be found.
base::StatusOr<DriverSet> GenerateDriverSet(const DriverSetOptions& options);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_DRIVER_SET_H_
