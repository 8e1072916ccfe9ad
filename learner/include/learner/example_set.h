// A small built-in trajectory set, so the simulator runs without any data file.
#ifndef LEARNER_EXAMPLE_SET_H_
#define LEARNER_EXAMPLE_SET_H_

#include <cstdint>

#include "learner/trajectory_set.h"

namespace scalestudy::learner {

// n trajectories with d features each, deterministic for `seed`: features are drawn uniformly
// from [-1, 1]^d and rescaled per feature to [0, 1], named f0 .. f{d-1}, ids t000, t001, ....
TrajectorySet MakeExampleTrajectorySet(int n = 120, int d = 4, std::uint64_t seed = 2021);

}  // namespace scalestudy::learner

#endif  // LEARNER_EXAMPLE_SET_H_
