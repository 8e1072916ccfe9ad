// Writing generated trajectory sets to a folder (the files the study server and the renderer
// read). Every file is CSV with a header row; the first column is the trajectory id.
#ifndef ENVIRONMENTS_SET_FILES_H_
#define ENVIRONMENTS_SET_FILES_H_

#include <string>
#include <vector>

#include "base/status.h"
#include "environments/driver_set.h"
#include "environments/fetch.h"

namespace scalestudy::environments {

// dir/features.csv (id + features), dir/controls.csv (id + steer_k, acceleration_k),
// dir/weights.csv (the weights each trajectory was optimised for), dir/states.csv (id, step,
// robot x y theta v, other x y theta v: the rollout, for rendering), dir/environment.txt.
// Creates dir if needed.
base::Status WriteDriverSet(const DriverSet& set, const std::string& dir);

// dir/features.csv and dir/factors.csv (id, drink, pan_orientation, route, max_height, speed),
// dir/environment.txt.
base::Status WriteFetchSet(const FetchSet& set, const std::string& dir);

// What a set folder holds, read back for rendering. Errors name the file and line.
struct DriverRollouts {
  std::vector<std::string> ids;
  std::vector<std::vector<DriverStep>> rollouts;
};
base::StatusOr<DriverRollouts> ReadDriverRollouts(const std::string& dir);

struct FetchTrajectories {
  std::vector<std::string> ids;
  std::vector<FetchTrajectory> trajectories;
};
base::StatusOr<FetchTrajectories> ReadFetchTrajectories(const std::string& dir);

// "driver" or "fetch", from dir/environment.txt.
base::StatusOr<std::string> ReadEnvironmentName(const std::string& dir);

// The features CSV alone, as the learner's loader reads it.
base::Status WriteFeaturesCsv(const learner::TrajectorySet& set, const std::string& path);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_SET_FILES_H_
