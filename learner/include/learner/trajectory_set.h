// A fixed set of N trajectories described by d features each: the robot's candidate paths.
#ifndef LEARNER_TRAJECTORY_SET_H_
#define LEARNER_TRAJECTORY_SET_H_

#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "learner/types.h"

namespace scalestudy::learner {

// Immutable N x d feature matrix phi (row i is phi(P_i)) with feature names and trajectory ids.
// Rewards are linear in the features: r(P_i, w) = phi.row(i) . w (paper eq. 1).
class TrajectorySet {
 public:
  // Requires features.rows() == ids.size() >= 2, features.cols() == feature_names.size() >= 1,
  // all entries finite and ids distinct; otherwise returns an error naming the problem.
  static base::StatusOr<TrajectorySet> Create(Matrix features,
                                              std::vector<std::string> feature_names,
                                              std::vector<std::string> ids);

  int size() const { return static_cast<int>(features_.rows()); }       // N
  int dimension() const { return static_cast<int>(features_.cols()); }  // d
  const Matrix& features() const { return features_; }
  auto feature(int i) const { return features_.row(i); }
  const std::vector<std::string>& feature_names() const { return feature_names_; }
  const std::vector<std::string>& ids() const { return ids_; }
  // Index of the trajectory with this id, or -1.
  int IndexOf(std::string_view id) const;

  // r(P_i, w) for all i: an N-vector.
  Vector Rewards(const Vector& w) const { return features_ * w; }
  // delta(w) = max_P phi_P . w - min_Q phi_Q . w over the set (paper eq. 4, in the notation of
  // section 3.3). Always >= 0.
  double MaxRewardGap(const Vector& w) const;
  // rho(w) = argmax_i phi_i . w (the planner over the set); ties go to the lowest index.
  int Optimal(const Vector& w) const;

 private:
  TrajectorySet(Matrix features, std::vector<std::string> feature_names,
                std::vector<std::string> ids)
      : features_(std::move(features)),
        feature_names_(std::move(feature_names)),
        ids_(std::move(ids)) {}

  Matrix features_;
  std::vector<std::string> feature_names_;
  std::vector<std::string> ids_;
};

// Parses a features CSV: a header row of feature names, optionally led by a column named `id`
// (without it, ids are the row numbers 0, 1, ...), then one row of numbers per trajectory.
// `source_name` is used in error messages, which name the line and column ("f.csv:3:2: ...").
// Blank lines are skipped; fields may be double-quoted.
base::StatusOr<TrajectorySet> ParseTrajectorySetCsv(std::string_view text,
                                                    std::string_view source_name);

// Reads and parses the file at `path` (the learner's only file I/O).
base::StatusOr<TrajectorySet> LoadTrajectorySetCsv(const std::string& path);

}  // namespace scalestudy::learner

#endif  // LEARNER_TRAJECTORY_SET_H_
