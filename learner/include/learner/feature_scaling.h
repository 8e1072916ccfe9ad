// Rescaling a trajectory set's features before learning. The reward is linear in the features
// (eq. 1) and the prior over w is uniform on the unit sphere, so the units of the features decide
// which weightings the prior favours: beside a feature spread over hundreds (energy in J), one
// spread over tenths (speed in m/s) gets almost no say in r(P, w) for most w on the sphere, and
// learning it takes many more queries. Rescaling each feature to a common spread gives every
// feature the same footing; pairwise comparisons only see feature differences, so a shift of a
// feature changes nothing.
#ifndef LEARNER_FEATURE_SCALING_H_
#define LEARNER_FEATURE_SCALING_H_

#include <string_view>
#include <vector>

#include "base/status.h"
#include "learner/trajectory_set.h"

namespace scalestudy::learner {

enum class FeatureScaling {
  kNone,    // the features as given
  kZScore,  // (x - mean) / standard deviation, per feature (population s.d. over the N rows)
  kRange,   // (x - min) / (max - min), per feature: into [0, 1]
};

// "none", "zscore", "range"; Parse names the valid words in its error.
std::string_view ToString(FeatureScaling scaling);
base::StatusOr<FeatureScaling> ParseFeatureScaling(std::string_view word);

// The set with every feature rescaled by `scaling`; ids and names unchanged. A constant feature
// (zero spread) carries no information about w and becomes 0 in every row.
TrajectorySet ScaleFeatures(const TrajectorySet& set, FeatureScaling scaling);

// The population standard deviation of each feature over the set's N rows (d values).
std::vector<double> FeatureSpreads(const TrajectorySet& set);

// The largest over the smallest non-zero spread of FeatureSpreads, or 1 when fewer than two
// features spread at all.
double FeatureSpreadRatio(const TrajectorySet& set);

}  // namespace scalestudy::learner

#endif  // LEARNER_FEATURE_SCALING_H_
