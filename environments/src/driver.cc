#include "environments/driver.h"

#include <algorithm>
#include <cmath>

namespace scalestudy::environments {

CarState StepCar(const CarState& s, double steer, double acceleration) {
  const double dt = DriverScenario::kDt;
  return {s.x + dt * s.v * std::cos(s.theta), s.y + dt * s.v * std::sin(s.theta),
          s.theta + dt * s.v * steer, s.v + dt * (acceleration - DriverScenario::kFriction * s.v)};
}

std::vector<DriverStep> SimulateDriver(const learner::Vector& controls) {
  const int per_segment = DriverScenario::kSteps / DriverScenario::kSegments;
  CarState robot = DriverScenario::RobotStart();
  CarState other = DriverScenario::OtherStart();
  const double other_speed = other.v;
  std::vector<DriverStep> steps;
  steps.reserve(DriverScenario::kSteps);
  for (int t = 0; t < DriverScenario::kSteps; ++t) {
    const int segment = t / per_segment;
    const double steer = std::clamp(controls[2 * segment], -1.0, 1.0);
    const double acceleration = std::clamp(controls[2 * segment + 1], -1.0, 1.0);
    robot = StepCar(robot, steer, acceleration);
    // The other car: straight, then a lane change to its left, then speeding up.
    const double other_steer = segment == 1 ? 1.0 : segment == 2 ? -1.0 : 0.0;
    other = StepCar(other, other_steer, segment >= 3 ? 1.3 * other_speed : other_speed);
    steps.push_back({robot, other});
  }
  return steps;
}

const std::vector<std::string>& DriverFeatureNames(DriverVariant variant) {
  static const std::vector<std::string> extended = {"lane_keeping",      "speed_deviation",
                                                    "heading",           "proximity_mean",
                                                    "proximity_max",     "jerk",
                                                    "progress",          "final_lane_left",
                                                    "final_lane_centre", "final_lane_right"};
  static const std::vector<std::string> original(extended.begin(), extended.begin() + 4);
  return variant == DriverVariant::kExtended ? extended : original;
}

learner::Vector DriverFeatures(const std::vector<DriverStep>& steps, DriverVariant variant) {
  const double n = static_cast<double>(steps.size());
  double lane = 0.0, speed = 0.0, heading = 0.0, proximity_sum = 0.0, proximity_max = 0.0;
  for (const DriverStep& s : steps) {
    double nearest = INFINITY;
    for (double c : DriverScenario::kLaneCentres)
      nearest = std::min(nearest, (s.robot.x - c) * (s.robot.x - c));
    lane += std::exp(-30.0 * nearest);
    speed += (1.0 - s.robot.v) * (1.0 - s.robot.v);
    heading += std::sin(s.robot.theta);
    const double dx = s.robot.x - s.other.x;
    const double dy = s.robot.y - s.other.y;
    const double proximity = std::exp(-(7.0 * dx * dx + 3.0 * dy * dy));
    proximity_sum += proximity;
    proximity_max = std::max(proximity_max, proximity);
  }
  learner::Vector f(variant == DriverVariant::kExtended ? 10 : 4);
  f[0] = lane / n / 0.15343634;
  f[1] = speed / n / 0.42202643;
  f[2] = heading / n / 0.06112367;
  f[3] = proximity_sum / n / 0.15258019;
  if (variant == DriverVariant::kOriginal) return f;
  f[4] = proximity_max / 0.10977646;
  double jerk = 0.0;
  for (size_t t = 2; t < steps.size(); ++t) {
    jerk += std::abs((steps[t].robot.v - steps[t - 1].robot.v) -
                     (steps[t - 1].robot.v - steps[t - 2].robot.v));
  }
  f[5] = steps.size() > 2 ? jerk / (n - 2) / 0.00317041 : 0.0;
  f[6] = (steps.back().robot.y - DriverScenario::RobotStart().y) / 1.01818467;
  for (int i = 0; i < 3; ++i) {
    f[7 + i] = std::abs(steps.back().robot.x - DriverScenario::kLaneCentres[i]) < 0.08 ? 1.0 : 0.0;
  }
  return f;
}

}  // namespace scalestudy::environments
