#include "learner/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scalestudy::learner {
namespace {

TEST(RngTest, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, MomentsOfTheDistributions) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0, usum = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal();
    sum += z;
    sum2 += z * z;
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    usum += u;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 30000; ++i) ++counts[rng.UniformInt(3)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(RngTest, UnitVectorIsOnTheSphereAndUnbiased) {
  Rng rng(3);
  Vector mean = Vector::Zero(5);
  for (int i = 0; i < 20000; ++i) {
    const Vector v = rng.UnitVector(5);
    ASSERT_NEAR(v.norm(), 1.0, 1e-12);
    mean += v;
  }
  EXPECT_LT((mean / 20000).norm(), 0.03);
}

TEST(RngTest, DerivedSeedsDependOnThePath) {
  EXPECT_EQ(DeriveSeed(1, {2, 3}), DeriveSeed(1, {2, 3}));
  EXPECT_NE(DeriveSeed(1, {2, 3}), DeriveSeed(1, {3, 2}));
  EXPECT_NE(DeriveSeed(1, {2}), DeriveSeed(2, {2}));
  EXPECT_NE(DeriveSeed(1, {0}), DeriveSeed(1, {0, 0}));
}

}  // namespace
}  // namespace scalestudy::learner
