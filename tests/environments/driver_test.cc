#include "environments/driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "environments/driver_set.h"
#include "learner/rng.h"

namespace scalestudy::environments {
namespace {

constexpr double kStraight = std::numbers::pi / 2;

// A hand-scripted trajectory: the robot drives straight at constant speed v in lane x0; the
// other car sits still at (ox, oy).
std::vector<DriverStep> Scripted(double x0, double v, double ox, double oy, int steps = 10) {
  std::vector<DriverStep> s;
  const double y_start = DriverScenario::RobotStart().y;
  for (int t = 0; t < steps; ++t) {
    s.push_back({{x0, y_start + v * 0.1 * (t + 1), kStraight, v}, {ox, oy, kStraight, 0.0}});
  }
  return s;
}

TEST(DriverFeaturesTest, HandComputedValues) {
  // In the centre lane at speed 1, the other car far away.
  const auto centre = DriverFeatures(Scripted(0.0, 1.0, 10.0, 10.0), DriverVariant::kExtended);
  EXPECT_NEAR(centre[0], 1.0 / 0.15343634, 1e-9);             // exp(0) at a lane centre
  EXPECT_NEAR(centre[1], 0.0, 1e-12);                         // speed 1
  EXPECT_NEAR(centre[2], 1.0 / 0.06112367, 1e-9);             // sin(pi/2)
  EXPECT_NEAR(centre[3], 0.0, 1e-12);                         // far from the other car
  EXPECT_NEAR(centre[5], 0.0, 1e-12);                         // constant speed: no jerk
  EXPECT_NEAR(centre[6], 10 * 0.1 * 1.0 / 1.01818467, 1e-9);  // 1.0 travelled along y
  EXPECT_EQ(centre[7], 0.0);
  EXPECT_EQ(centre[8], 1.0);  // ends in the centre lane
  EXPECT_EQ(centre[9], 0.0);

  // Between lanes (x = 0.085, the lane boundary), at speed 0.5.
  const auto between = DriverFeatures(Scripted(0.085, 0.5, 10.0, 10.0), DriverVariant::kExtended);
  EXPECT_NEAR(between[0], std::exp(-30 * 0.085 * 0.085) / 0.15343634, 1e-9);
  EXPECT_NEAR(between[1], 0.25 / 0.42202643, 1e-9);
  EXPECT_EQ(between[7] + between[8] + between[9], 0.0);  // 0.085 from both centres: no lane

  // Level with the other car, 0.17 to its side, the whole time.
  std::vector<DriverStep> side;
  for (int t = 0; t < 4; ++t)
    side.push_back({{0.17, 0.0, kStraight, 1.0}, {0.0, 0.0, kStraight, 1.0}});
  const auto beside = DriverFeatures(side, DriverVariant::kExtended);
  const double proximity = std::exp(-7 * 0.17 * 0.17);
  EXPECT_NEAR(beside[3], proximity / 0.15258019, 1e-9);
  EXPECT_NEAR(beside[4], proximity / 0.10977646, 1e-9);
  EXPECT_EQ(beside[9], 1.0);  // right lane

  // Jerk: speeds 1, 1, 1.1, 1.1 -> second differences 0.1, -0.1 -> mean |.| = 0.1.
  std::vector<DriverStep> jerky;
  for (double v : {1.0, 1.0, 1.1, 1.1})
    jerky.push_back({{0, 0, kStraight, v}, {5, 5, kStraight, 0}});
  EXPECT_NEAR(DriverFeatures(jerky, DriverVariant::kExtended)[5], 0.1 / 0.00317041, 1e-9);

  // Heading 30 degrees off the road: sin(pi/2 - pi/6) = cos(pi/6).
  std::vector<DriverStep> turned = Scripted(0.0, 1.0, 10, 10, 3);
  for (auto& s : turned) s.robot.theta = kStraight - std::numbers::pi / 6;
  EXPECT_NEAR(DriverFeatures(turned, DriverVariant::kExtended)[2],
              std::cos(std::numbers::pi / 6) / 0.06112367, 1e-9);

  EXPECT_EQ(DriverFeatures(Scripted(0, 1, 10, 10), DriverVariant::kOriginal).size(), 4);
  EXPECT_EQ(DriverFeatureNames(DriverVariant::kExtended).size(), 10u);
}

TEST(DriverDynamicsTest, EulerStepOfTheCarModel) {
  const CarState s{0.0, 0.0, kStraight, 0.5};
  const CarState next = StepCar(s, 1.0, 1.0);
  EXPECT_NEAR(next.x, 0.0, 1e-12);
  EXPECT_NEAR(next.y, 0.05, 1e-12);
  EXPECT_NEAR(next.theta, kStraight + 0.05, 1e-12);     // v * steer * dt
  EXPECT_NEAR(next.v, 0.5 + 0.1 * (1.0 - 0.5), 1e-12);  // acceleration - friction * v
  // Positive steering at heading pi/2 turns towards -x, the left lane.
  learner::Vector controls = learner::Vector::Zero(10);
  controls[0] = 1.0;
  controls[1] = 0.4;
  EXPECT_LT(SimulateDriver(controls).back().robot.x, -0.05);
  EXPECT_EQ(SimulateDriver(controls).size(), 50u);
}

TEST(DriverSetTest, DistinctDeterministicAndOptimised) {
  DriverSetOptions options;
  options.size = 30;
  options.seed = 5;
  const DriverSet a = GenerateDriverSet(options).value();
  const DriverSet b = GenerateDriverSet(options).value();
  ASSERT_EQ(a.features.size(), 30);
  EXPECT_EQ(a.features.features(), b.features.features());
  EXPECT_EQ(a.controls, b.controls);
  for (int i = 0; i < a.features.size(); ++i) {
    for (int j = i + 1; j < a.features.size(); ++j) {
      EXPECT_GE((a.features.feature(i) - a.features.feature(j)).cwiseAbs().maxCoeff(),
                options.duplicate_tolerance);
    }
    // The stored features are those of the stored controls' rollout.
    EXPECT_LT((DriverFeatures(SimulateDriver(a.controls.row(i).transpose()), options.variant) -
               a.features.feature(i).transpose())
                  .norm(),
              1e-9);
  }
  // Each optimised trajectory beats random controls for its own weights.
  learner::Rng rng(9);
  for (int i = 0; i < a.features.size(); ++i) {
    const learner::Vector w = a.weights.row(i).transpose();
    const double optimised = a.features.feature(i).dot(w);
    int beaten = 0;
    for (int r = 0; r < 50; ++r) {
      learner::Vector u(10);
      for (int k = 0; k < 10; ++k) u[k] = 2 * rng.Uniform() - 1;
      beaten += DriverFeatures(SimulateDriver(u), options.variant).dot(w) > optimised;
    }
    EXPECT_EQ(beaten, 0) << "trajectory " << i;
  }
  options.seed = 6;
  EXPECT_NE(GenerateDriverSet(options)->controls, a.controls);
}

TEST(DriverSetTest, OriginalVariantHasFourFeatures) {
  DriverSetOptions options;
  options.size = 10;
  options.variant = DriverVariant::kOriginal;
  const DriverSet set = GenerateDriverSet(options).value();
  EXPECT_EQ(set.features.dimension(), 4);
  EXPECT_EQ(set.features.feature_names()[0], "lane_keeping");
}

}  // namespace
}  // namespace scalestudy::environments
