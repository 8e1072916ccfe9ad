#include "learner/example_set.h"

#include <cstdio>

#include "learner/rng.h"

namespace scalestudy::learner {

TrajectorySet MakeExampleTrajectorySet(int n, int d, std::uint64_t seed) {
  Rng rng(seed);
  Matrix features(n, d);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) features(i, j) = 2.0 * rng.Uniform() - 1.0;
  }
  for (int j = 0; j < d; ++j) {
    const double lo = features.col(j).minCoeff();
    const double hi = features.col(j).maxCoeff();
    features.col(j) = (features.col(j).array() - lo) / (hi > lo ? hi - lo : 1.0);
  }
  std::vector<std::string> names;
  for (int j = 0; j < d; ++j) names.push_back("f" + std::to_string(j));
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) {
    char id[16];
    std::snprintf(id, sizeof(id), "t%03d", i);
    ids.push_back(id);
  }
  return TrajectorySet::Create(std::move(features), std::move(names), std::move(ids)).value();
}

}  // namespace scalestudy::learner
