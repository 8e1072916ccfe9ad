// The Fetch serving task of the paper's user study (section 6, appendix C): the robot carries a
// drink past a pan on the table to a customer.
//
// Geometry (table units; u along the path from the robot, u = 0, to the customer, u = 1; z is
// depth, positive = behind the pan as seen from the front; h is height above the table):
//  - the pan: a cylinder of radius 0.12 and height 0.12 centred at (u, z) = (0.5, 0);
//  - its handle: a segment rising from the rim at h = 0.12 to h = 0.20 over 0.16, pointing
//    towards the robot (orientation 0: from u = 0.38 to 0.22 at z = 0) or to the back
//    (orientation 1: from z = 0.12 to 0.28 at u = 0.5);
//  - the drink: a sphere of radius 0.03 moved along
//      u(s) = s,  z(s) = route == behind ? 0.25 sin(pi s) : 0,
//      h(s) = 0.05 + (peak - 0.05) sin(pi s),  s in [0, 1],
//    with peak = 0.05 + 0.35 height going behind the pan and 0.17 + 0.30 height going over it;
//  - speed sets how fast s advances (the video's pace), not the path.
// The robot HITS THE PAN when the drink's sphere comes within the handle's radius (0.01) of the
// handle, or enters the pan's cylinder, anywhere along the path (checked on 2001 points of s).
#ifndef ENVIRONMENTS_FETCH_H_
#define ENVIRONMENTS_FETCH_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "learner/trajectory_set.h"

namespace scalestudy::environments {

enum class Drink { kOrangeJuice = 0, kWater = 1, kMilk = 2 };
std::string ToString(Drink drink);

enum class FetchRoute { kBehind = 0, kOver = 1 };

struct FetchTrajectory {
  Drink drink = Drink::kOrangeJuice;
  int pan_orientation = 0;  // 0: handle towards the robot, 1: handle to the back
  FetchRoute route = FetchRoute::kBehind;
  double max_height = 0.0;  // in {0, 1/3, 2/3, 1}
  double speed = 0.0;       // in {0, 1/3, 2/3, 1}
};

struct FetchPoint {
  double u, z, h;
};

// The drink's centre at path parameter s in [0, 1].
FetchPoint FetchPathPoint(const FetchTrajectory& t, double s);

// The path parameter s at which the drink first touches the pan or its handle, if it does.
std::optional<double> FirstContact(const FetchTrajectory& t);
// Whether the drink touches the pan or its handle anywhere along the path (see above).
inline bool HitsPan(const FetchTrajectory& t) { return FirstContact(t).has_value(); }

// The 8 features in the paper's order: speed, max_height, drink_orange_juice, drink_water,
// drink_milk, pan_orientation, over_pan (1 over, 0 behind), hits_pan.
const std::vector<std::string>& FetchFeatureNames();
std::array<double, 8> FetchFeatures(const FetchTrajectory& t);

struct FetchSet {
  learner::TrajectorySet features;            // ids f000, f001, ...
  std::vector<FetchTrajectory> trajectories;  // the factors of each row
};

// All 3 x 2 x 2 x 4 x 4 = 192 factor combinations are distinct trajectories; the set keeps
// `size` of them (default 120, as in the paper), balanced over drink x route x orientation
// (size / 12 of the 16 height x speed combinations in each of those 12 cells, chosen by the
// seed). size must be a multiple of 12 in [12, 192].
base::StatusOr<FetchSet> GenerateFetchSet(int size = 120, std::uint64_t seed = 1);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_FETCH_H_
