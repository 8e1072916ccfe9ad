#include "learner/feature_scaling.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scalestudy::learner {
namespace {

// Speed around 1 m/s beside energy around 100 J, and a constant feature.
TrajectorySet PhysicalUnits() {
  return ParseTrajectorySetCsv(
             "id,speed,energy,constant\n"
             "a,0.8,120,3\nb,1.1,80,3\nc,1.4,95,3\nd,0.9,140,3\n",
             "units.csv")
      .value();
}

TEST(FeatureScalingTest, ZScoreGivesEveryFeatureMeanZeroAndUnitSpread) {
  const TrajectorySet raw = PhysicalUnits();
  const TrajectorySet scaled = ScaleFeatures(raw, FeatureScaling::kZScore);
  ASSERT_EQ(scaled.ids(), raw.ids());
  ASSERT_EQ(scaled.feature_names(), raw.feature_names());
  // By hand: speed has mean 1.05 and population s.d. sqrt(0.0525) = 0.229129...
  const double speed_sd = std::sqrt((0.0625 + 0.0025 + 0.1225 + 0.0225) / 4);
  EXPECT_NEAR(scaled.features()(0, 0), (0.8 - 1.05) / speed_sd, 1e-12);
  EXPECT_NEAR(scaled.features()(2, 0), (1.4 - 1.05) / speed_sd, 1e-12);
  for (int j = 0; j < 2; ++j) {
    double sum = 0, squares = 0;
    for (int i = 0; i < scaled.size(); ++i) {
      sum += scaled.features()(i, j);
      squares += scaled.features()(i, j) * scaled.features()(i, j);
    }
    EXPECT_NEAR(sum / scaled.size(), 0.0, 1e-12) << j;
    EXPECT_NEAR(squares / scaled.size(), 1.0, 1e-12) << j;
  }
  for (int i = 0; i < scaled.size(); ++i) EXPECT_EQ(scaled.features()(i, 2), 0.0);
}

TEST(FeatureScalingTest, RangeMapsEveryFeatureOntoZeroToOne) {
  const TrajectorySet scaled = ScaleFeatures(PhysicalUnits(), FeatureScaling::kRange);
  EXPECT_NEAR(scaled.features()(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(scaled.features()(2, 0), 1.0, 1e-12);
  EXPECT_NEAR(scaled.features()(1, 0), 0.3 / 0.6, 1e-12);
  EXPECT_NEAR(scaled.features()(1, 1), 0.0, 1e-12);
  EXPECT_NEAR(scaled.features()(3, 1), 1.0, 1e-12);
  EXPECT_NEAR(scaled.features()(2, 1), 15.0 / 60.0, 1e-12);
  for (int i = 0; i < scaled.size(); ++i) EXPECT_EQ(scaled.features()(i, 2), 0.0);
}

TEST(FeatureScalingTest, NoneKeepsTheSetAndTheRatioComparesSpreads) {
  const TrajectorySet raw = PhysicalUnits();
  EXPECT_EQ(ScaleFeatures(raw, FeatureScaling::kNone).features(), raw.features());
  const std::vector<double> spreads = FeatureSpreads(raw);
  ASSERT_EQ(spreads.size(), 3u);
  double mean = (120 + 80 + 95 + 140) / 4.0, squares = 0;
  for (double x : {120.0, 80.0, 95.0, 140.0}) squares += (x - mean) * (x - mean);
  EXPECT_NEAR(spreads[1], std::sqrt(squares / 4), 1e-12);
  EXPECT_EQ(spreads[2], 0.0);
  // The constant feature does not count; energy's spread over speed's.
  EXPECT_NEAR(FeatureSpreadRatio(raw), spreads[1] / spreads[0], 1e-12);
  EXPECT_GT(FeatureSpreadRatio(raw), 10);
  EXPECT_NEAR(FeatureSpreadRatio(ScaleFeatures(raw, FeatureScaling::kZScore)), 1.0, 1e-12);
}

TEST(FeatureScalingTest, WordsRoundTrip) {
  for (FeatureScaling s : {FeatureScaling::kNone, FeatureScaling::kZScore, FeatureScaling::kRange})
    EXPECT_EQ(ParseFeatureScaling(ToString(s)).value(), s);
  const auto bad = ParseFeatureScaling("z-score");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("zscore, range or none"), std::string::npos);
}

}  // namespace
}  // namespace scalestudy::learner
