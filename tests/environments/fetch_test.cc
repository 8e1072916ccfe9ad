#include "environments/fetch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace scalestudy::environments {
namespace {

TEST(FetchSetTest, HundredTwentyDistinctBalancedRows) {
  const FetchSet set = GenerateFetchSet().value();
  ASSERT_EQ(set.features.size(), 120);
  EXPECT_EQ(set.features.dimension(), 8);
  std::set<std::vector<double>> rows;
  for (int i = 0; i < 120; ++i) {
    const auto row = set.features.feature(i);
    rows.insert(std::vector<double>(row.data(), row.data() + 8));
    EXPECT_EQ(row[2] + row[3] + row[4], 1.0);  // one drink
  }
  EXPECT_EQ(rows.size(), 120u);
  for (int j = 2; j <= 4; ++j) EXPECT_EQ(set.features.features().col(j).sum(), 40.0);
  EXPECT_EQ(set.features.features().col(6).sum(), 60.0);  // half over the pan
  EXPECT_EQ(set.features.features().col(5).sum(), 60.0);
  // Deterministic for a seed, different for another.
  EXPECT_EQ(GenerateFetchSet(120, 1)->features.features(), set.features.features());
  EXPECT_NE(GenerateFetchSet(120, 2)->features.features(), set.features.features());
  EXPECT_EQ(GenerateFetchSet(192, 1)->features.size(), 192);
  EXPECT_FALSE(GenerateFetchSet(100, 1).ok());
}

// The hit rule against its documentation: an independent sweep of the documented geometry.
TEST(FetchHitTest, MatchesTheDocumentedGeometry) {
  for (int orientation = 0; orientation < 2; ++orientation) {
    for (int route = 0; route < 2; ++route) {
      for (int h = 0; h < 4; ++h) {
        const FetchTrajectory t{Drink::kMilk, orientation, static_cast<FetchRoute>(route), h / 3.0,
                                0.5};
        // Handle as documented, sampled densely; pan as a cylinder.
        bool expected = false;
        for (int i = 0; i <= 4000 && !expected; ++i) {
          const double s = i / 4000.0;
          const double arc = std::sin(M_PI * s);
          const double peak = route == 1 ? 0.17 + 0.30 * t.max_height : 0.05 + 0.35 * t.max_height;
          const double u = s, z = route == 1 ? 0.0 : 0.25 * arc, hh = 0.05 + (peak - 0.05) * arc;
          const double radial = std::hypot(u - 0.5, z);
          if (radial < 0.12 + 0.03 && hh < 0.12 + 0.03 &&
              std::hypot(std::max(0.0, radial - 0.12), std::max(0.0, hh - 0.12)) < 0.03) {
            expected = true;
          }
          for (int k = 0; k <= 400 && !expected; ++k) {
            const double a = k / 400.0;
            const double hu = orientation == 0 ? 0.38 - 0.16 * a : 0.5;
            const double hz = orientation == 0 ? 0.0 : 0.12 + 0.16 * a;
            const double hh2 = 0.12 + 0.08 * a;
            if (std::sqrt((u - hu) * (u - hu) + (z - hz) * (z - hz) + (hh - hh2) * (hh - hh2)) <
                0.04 - 1e-4) {
              expected = true;
            }
          }
        }
        EXPECT_EQ(HitsPan(t), expected)
            << "orientation " << orientation << " route " << route << " h " << h;
      }
    }
  }
  // The cases the documentation describes: over the pan low with the handle towards the robot
  // clips the handle; high paths never hit; speed does not matter.
  EXPECT_TRUE(HitsPan({Drink::kWater, 0, FetchRoute::kOver, 0.0, 0.0}));
  EXPECT_FALSE(HitsPan({Drink::kWater, 0, FetchRoute::kOver, 1.0, 0.0}));
  EXPECT_FALSE(HitsPan({Drink::kWater, 1, FetchRoute::kOver, 0.0, 0.0}));
  EXPECT_TRUE(HitsPan({Drink::kWater, 1, FetchRoute::kBehind, 1 / 3.0, 0.0}));
  EXPECT_EQ(HitsPan({Drink::kWater, 1, FetchRoute::kBehind, 1 / 3.0, 1.0}),
            HitsPan({Drink::kWater, 1, FetchRoute::kBehind, 1 / 3.0, 0.0}));
}

}  // namespace
}  // namespace scalestudy::environments
