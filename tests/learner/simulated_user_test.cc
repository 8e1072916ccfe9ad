#include "learner/simulated_user.h"

#include <gtest/gtest.h>

#include "learner/feedback_model.h"
#include "test_util.h"

namespace scalestudy::learner {
namespace {

TEST(SimulatedUserTest, NoiselessPsiFollowsEquationSeven) {
  Matrix features(3, 1);
  features << 0, 1, 4;
  const TrajectorySet set = testing::MakeSet(features);
  Vector w(1);
  w << 1;
  const SimulatedUser user(set, w, 0.5, 0.0);  // delta = 4, alpha * delta = 2
  EXPECT_DOUBLE_EQ(user.NoiselessPsi(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(user.NoiselessPsi(0, 1), -0.5);
  EXPECT_DOUBLE_EQ(user.NoiselessPsi(2, 0), 1.0);
  const SliderScale scale = SliderScale::Scale(0.1);
  Rng rng(1);
  EXPECT_DOUBLE_EQ(scale.Level(user.AnswerLevel(1, 0, scale, rng)),
                   0.5);  // psi > 0 prefers the first
}

TEST(SimulatedUserTest, AnswerFrequenciesMatchTheModel) {
  Matrix features(3, 1);
  features << 0, 0.37, 1;  // delta = 1
  const TrajectorySet set = testing::MakeSet(features);
  Vector w(1);
  w << 1;
  const SimulatedUser user(set, w, 1.0, 0.2);
  const double psi = user.NoiselessPsi(1, 0);
  ASSERT_NEAR(psi, 0.37, 1e-12);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.25), 0.2).value();
  std::vector<int> counts(model.num_levels(), 0);
  Rng rng(12);
  const int n = 100000;
  for (int i = 0; i < n; ++i) ++counts[user.AnswerLevel(1, 0, model.scale(), rng)];
  for (int k = 0; k < model.num_levels(); ++k) {
    const double p = model.Probability(k, psi);
    EXPECT_NEAR(counts[k] / static_cast<double>(n), p, 4.0 * std::sqrt(p * (1 - p) / n) + 1e-4)
        << "level " << k;
  }
}

}  // namespace
}  // namespace scalestudy::learner
