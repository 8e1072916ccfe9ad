// The driver environment (paper appendix C; Sadigh et al. 2016, Biyik et al. 2019): a robot car
// and one other car on a straight three-lane road, seen from above.
//
// Coordinates: x is ACROSS the road (lane centres at x = -0.17, 0, 0.17; negative x is the
// left lane when looking along the direction of travel), y is ALONG the road (cars drive towards
// +y). Heading theta is measured from the +x axis, so theta = pi/2 is driving straight along the
// road. (The paper's table writes "x(t_final) - x(0)" for progress and y for the final lane;
// with x across the road, as its prose says, those are y and x here, so that each feature means
// what its name says.)
#ifndef ENVIRONMENTS_DRIVER_H_
#define ENVIRONMENTS_DRIVER_H_

#include <array>
#include <string>
#include <vector>

#include "learner/types.h"

namespace scalestudy::environments {

struct CarState {
  double x = 0.0;      // across the road
  double y = 0.0;      // along the road
  double theta = 0.0;  // heading from +x, radians
  double v = 0.0;      // speed
};

struct DriverStep {
  CarState robot;
  CarState other;
};

// Scenario constants shared by simulation, features and rendering.
struct DriverScenario {
  static constexpr double kLaneWidth = 0.17;
  static constexpr std::array<double, 3> kLaneCentres = {-0.17, 0.0, 0.17};  // left, centre, right
  static constexpr double kDt = 0.1;                                         // seconds per step
  static constexpr int kSteps = 50;                                          // horizon
  static constexpr int kSegments = 5;  // each control held for kSteps / kSegments steps
  static constexpr int kControlCount = 2 * kSegments;  // (steer, acceleration) per segment
  static constexpr double kFriction = 1.0;
  // The robot starts in the centre lane; the other car starts ahead in the right lane and
  // changes into the centre lane (steer +1 then -1) before speeding up.
  static CarState RobotStart() { return {0.0, -0.3, 1.5707963267948966, 0.4}; }
  static CarState OtherStart() { return {0.17, 0.0, 1.5707963267948966, 0.41}; }
};

// Car dynamics, one Euler step of kDt: x' = v cos(theta), y' = v sin(theta),
// theta' = v * steer, v' = acceleration - friction * v. Controls are in [-1, 1].
CarState StepCar(const CarState& s, double steer, double acceleration);

// Rolls out the scenario for controls (steer_0, acc_0, steer_1, acc_1, ...) of size
// kControlCount, clamped to [-1, 1]. Returns kSteps states, the first after one step (as the
// reference environment records them).
std::vector<DriverStep> SimulateDriver(const learner::Vector& controls);

enum class DriverVariant {
  kExtended,  // the 10 features of the paper's "Extended Driver" table
  kOriginal,  // the 4 features of Biyik et al. 2019 (the first four below)
};

// Feature names in column order.
const std::vector<std::string>& DriverFeatureNames(DriverVariant variant);

// The features of a rolled-out trajectory (paper appendix C, with its normalisation constants):
//  lane_keeping     mean exp(-30 min_i (x - c_i)^2) / 0.15343634    (higher: nearer a lane centre)
//  speed_deviation  mean (1 - v)^2 / 0.42202643                      (higher: further from speed 1)
//  heading          mean sin(theta) / 0.06112367                     (higher: straighter along the
//  road) proximity_mean   mean exp(-(7 dx^2 + 3 dy^2)) / 0.15258019        (higher: closer to the
//  other car) proximity_max    max  exp(-(7 dx^2 + 3 dy^2)) / 0.10977646        (higher: a closer
//  closest approach) jerk             mean |second difference of v| / 0.00317041       (higher:
//  less smooth) progress         (y(T) - y(0)) / 1.01818467                       (distance
//  travelled along the road) final_lane_left / _centre / _right: 1 if |x(T) - c_i| < 0.08
// dx, dy are robot minus other car. y(0) is the start position.
learner::Vector DriverFeatures(const std::vector<DriverStep>& steps, DriverVariant variant);

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_DRIVER_H_
