#include "learner/slider_scale.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scalestudy::learner {
namespace {

TEST(SliderScaleTest, LevelCountsMatchThePaper) {
  EXPECT_EQ(SliderScale::Scale(0.1).num_levels(), 21);
  EXPECT_EQ(SliderScale::Scale(1.0).num_levels(), 3);  // soft choice {-1, 0, 1}
  EXPECT_EQ(SliderScale::Scale(2.0).num_levels(), 2);  // strict choice {-1, 1}
  EXPECT_EQ(SliderScale::Scale(0.05).num_levels(), 41);
  const SliderScale soft = SliderScale::Scale(1.0);
  EXPECT_DOUBLE_EQ(soft.Level(0), -1.0);
  EXPECT_DOUBLE_EQ(soft.Level(1), 0.0);
  EXPECT_DOUBLE_EQ(soft.Level(2), 1.0);
  const SliderScale strict = SliderScale::Scale(2.0);
  EXPECT_DOUBLE_EQ(strict.Level(0), -1.0);
  EXPECT_DOUBLE_EQ(strict.Level(1), 1.0);
}

TEST(SliderScaleTest, LevelsAreExactlyOnTheGrid) {
  const SliderScale s = SliderScale::Scale(0.1);
  for (int k = 0; k < s.num_levels(); ++k) {
    EXPECT_NEAR(s.Level(k), -1.0 + 0.1 * k, 1e-12);
    EXPECT_EQ(s.LevelIndexOf(s.Level(k)), k);
  }
  EXPECT_DOUBLE_EQ(s.Level(20), 1.0);
  EXPECT_EQ(s.LevelIndexOf(0.35), -1);
  EXPECT_EQ(s.LevelIndexOf(1.1), -1);
  EXPECT_EQ(s.LevelIndexOf(std::nan("")), -1);
}

TEST(SliderScaleTest, NearestLevelRoundsIntoTheBins) {
  const SliderScale s = SliderScale::Scale(0.1);
  EXPECT_EQ(s.NearestLevel(0.0), 10);
  EXPECT_EQ(s.NearestLevel(0.04), 10);
  EXPECT_EQ(s.NearestLevel(0.06), 11);
  EXPECT_EQ(s.NearestLevel(-0.06), 9);
  EXPECT_EQ(s.NearestLevel(5.0), 20);
  EXPECT_EQ(s.NearestLevel(-5.0), 0);
  const SliderScale strict = SliderScale::Scale(2.0);
  EXPECT_EQ(strict.NearestLevel(-0.01), 0);
  EXPECT_EQ(strict.NearestLevel(0.01), 1);
  // Each level's bin is [lower, upper): the rounding and the bins agree.
  for (double x = -1.3; x <= 1.3; x += 0.0137) {
    const int k = s.NearestLevel(x);
    EXPECT_GE(x, s.BinLower(k));
    EXPECT_LT(x, s.BinUpper(k));
  }
}

TEST(SliderScaleTest, RejectsStepsThatDoNotDivideTwo) {
  for (double bad : {0.0, -0.1, 0.3, 2.5, 0.7, std::nan("")}) {
    auto s = SliderScale::Create(bad);
    EXPECT_FALSE(s.ok()) << bad;
    if (!s.ok()) {
      EXPECT_NE(s.status().message().find("epsilon"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace scalestudy::learner
