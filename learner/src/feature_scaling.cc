#include "learner/feature_scaling.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace scalestudy::learner {

std::string_view ToString(FeatureScaling scaling) {
  switch (scaling) {
    case FeatureScaling::kNone:
      return "none";
    case FeatureScaling::kZScore:
      return "zscore";
    case FeatureScaling::kRange:
      return "range";
  }
  std::abort();
}

base::StatusOr<FeatureScaling> ParseFeatureScaling(std::string_view word) {
  for (FeatureScaling s : {FeatureScaling::kNone, FeatureScaling::kZScore, FeatureScaling::kRange})
    if (word == ToString(s)) return s;
  return base::Status::Error("unknown feature normalization '" + std::string(word) +
                             "' (expected zscore, range or none)");
}

std::vector<double> FeatureSpreads(const TrajectorySet& set) {
  const Matrix& phi = set.features();
  std::vector<double> spreads;
  for (int j = 0; j < set.dimension(); ++j) {
    const double mean = phi.col(j).mean();
    spreads.push_back(std::sqrt((phi.col(j).array() - mean).square().mean()));
  }
  return spreads;
}

double FeatureSpreadRatio(const TrajectorySet& set) {
  std::vector<double> spreads = FeatureSpreads(set);
  std::erase_if(spreads, [](double s) { return !(s > 0); });
  if (spreads.size() < 2) return 1.0;
  const auto [smallest, largest] = std::minmax_element(spreads.begin(), spreads.end());
  return *largest / *smallest;
}

TrajectorySet ScaleFeatures(const TrajectorySet& set, FeatureScaling scaling) {
  if (scaling == FeatureScaling::kNone) return set;
  Matrix phi = set.features();
  const std::vector<double> spreads = FeatureSpreads(set);
  for (int j = 0; j < set.dimension(); ++j) {
    double offset = 0.0, scale = 0.0;
    if (scaling == FeatureScaling::kZScore) {
      offset = phi.col(j).mean();
      scale = spreads[static_cast<size_t>(j)];
    } else {
      offset = phi.col(j).minCoeff();
      scale = phi.col(j).maxCoeff() - offset;
    }
    if (scale > 0) {
      phi.col(j) = (phi.col(j).array() - offset) / scale;
    } else {
      phi.col(j).setZero();
    }
  }
  // Same ids and names, finite entries: Create cannot fail.
  return TrajectorySet::Create(std::move(phi), set.feature_names(), set.ids()).value();
}

}  // namespace scalestudy::learner
