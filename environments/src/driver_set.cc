#include "environments/driver_set.h"

#include <cstdio>

namespace scalestudy::environments {

base::StatusOr<DriverSet> GenerateDriverSet(const DriverSetOptions& options) {
  if (options.size < 2) return base::Status::Error("size must be at least 2");
  const int d = static_cast<int>(DriverFeatureNames(options.variant).size());
  learner::Rng rng(options.seed);
  std::vector<learner::Vector> features, controls, weights;
  std::vector<std::vector<DriverStep>> rollouts;
  const int max_candidates = options.size * options.max_candidates_per_trajectory;
  for (int candidate = 0;
       candidate < max_candidates && static_cast<int>(features.size()) < options.size;
       ++candidate) {
    const learner::Vector w = rng.UnitVector(d);
    auto reward = [&](const learner::Vector& u) {
      return DriverFeatures(SimulateDriver(u), options.variant).dot(w);
    };
    const OptimizationResult best = MaximizeCrossEntropy(reward, DriverScenario::kControlCount,
                                                         -1.0, 1.0, options.optimizer, rng);
    std::vector<DriverStep> steps = SimulateDriver(best.x);
    learner::Vector phi = DriverFeatures(steps, options.variant);
    bool duplicate = false;
    for (const auto& other : features) {
      if ((other - phi).cwiseAbs().maxCoeff() < options.duplicate_tolerance) {
        duplicate = true;
        break;
      }
    }
    if (duplicate) continue;
    features.push_back(std::move(phi));
    controls.push_back(best.x);
    weights.push_back(w);
    rollouts.push_back(std::move(steps));
  }
  const int n = static_cast<int>(features.size());
  if (n < options.size) {
    return base::Status::Error("found only " + std::to_string(n) + " distinct trajectories of " +
                               std::to_string(options.size) + " requested");
  }
  learner::Matrix feature_matrix(n, d), control_matrix(n, DriverScenario::kControlCount),
      weight_matrix(n, d);
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) {
    feature_matrix.row(i) = features[i];
    control_matrix.row(i) = controls[i];
    weight_matrix.row(i) = weights[i];
    char id[16];
    std::snprintf(id, sizeof(id), "d%03d", i);
    ids.push_back(id);
  }
  auto set = learner::TrajectorySet::Create(std::move(feature_matrix),
                                            DriverFeatureNames(options.variant), std::move(ids));
  if (!set.ok()) return set.status();
  return DriverSet{std::move(set).value(), std::move(control_matrix), std::move(weight_matrix),
                   std::move(rollouts)};
}

}  // namespace scalestudy::environments
