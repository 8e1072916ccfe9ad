#include "learner/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace scalestudy::learner {
namespace {

TEST(AlignmentTest, IsTheCosine) {
  Vector a(2), b(2);
  a << 1, 0;
  b << 1, 1;
  EXPECT_NEAR(Alignment(a, b), 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(Alignment(3 * a, b), 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(Alignment(-a, a), -1.0, 1e-12);
  EXPECT_EQ(Alignment(Vector::Zero(2), b), 0.0);
}

TEST(RelativeRewardTest, MatchesTheReferenceFormulaByHand) {
  Matrix features(3, 2);
  features << 0, 0, 1, 0, 0, 2;
  const TrajectorySet set = testing::MakeSet(features);
  Vector w_true(2), w_hat(2);
  w_true << 1, 1;  // rewards 0, 1, 2: best is trajectory 2, worst 0
  w_hat << 1, 0;   // picks trajectory 1
  EXPECT_NEAR(RelativeReward(set, w_hat, w_true), 0.5, 1e-12);
  EXPECT_NEAR(RelativeReward(set, w_true, w_true), 1.0, 1e-12);
  w_hat << -1, -1;  // picks trajectory 0, the worst
  EXPECT_NEAR(RelativeReward(set, w_hat, w_true), 0.0, 1e-12);
  // Invariant to shifting every feature (the paper's plain ratio is not).
  Matrix shifted = features.array() + 10.0;
  w_hat << 1, 0;
  EXPECT_NEAR(RelativeReward(testing::MakeSet(shifted), w_hat, w_true), 0.5, 1e-12);
  // All rewards equal: 1.
  EXPECT_EQ(RelativeReward(set, w_hat, Vector::Zero(2)), 1.0);
}

TEST(ValidationLogLikelihoodTest, EqualsLogOfTheMeanLikelihood) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(6, 3, 51));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.3).value();
  const Posterior posterior = testing::RandomPosterior(set, 25, 2);
  const std::vector<Answer> validation = {{0, 1, 14}, {2, 3, 3}, {4, 5, 10}, {1, 4, 20}};
  // Direct: the mean over samples of the product of probabilities (no underflow at this size).
  double mean = 0.0;
  for (const auto& s : posterior.samples) {
    double product = 1.0;
    for (const auto& a : validation) {
      const double gap = (set.feature(a.p) - set.feature(a.q)).dot(s.w);
      product *= model.Probability(a.level, Psi(gap, s.alpha, s.delta));
    }
    mean += product / posterior.samples.size();
  }
  EXPECT_NEAR(ValidationLogLikelihood(set, model, posterior, validation), std::log(mean), 1e-10);
}

TEST(ValidationLogLikelihoodTest, MixedScalesMultiplyInsideTheExpectation) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(6, 3, 53));
  const FeedbackModel scale = FeedbackModel::Create(SliderScale::Scale(0.1), 0.3).value();
  const FeedbackModel soft = FeedbackModel::Create(SliderScale::Scale(1.0), 0.3).value();
  const Posterior posterior = testing::RandomPosterior(set, 20, 4);
  const std::vector<Answer> scale_answers = {{0, 1, 14}, {2, 3, 3}};
  const std::vector<Answer> soft_answers = {{4, 5, 0}, {1, 4, 2}};
  double mean = 0.0;
  for (const auto& s : posterior.samples) {
    auto p = [&](const FeedbackModel& model, const Answer& a) {
      const double gap = (set.feature(a.p) - set.feature(a.q)).dot(s.w);
      return model.Probability(a.level, Psi(gap, s.alpha, s.delta));
    };
    mean += p(scale, scale_answers[0]) * p(scale, scale_answers[1]) * p(soft, soft_answers[0]) *
            p(soft, soft_answers[1]) / posterior.samples.size();
  }
  const ValidationAnswers parts[] = {{&scale, scale_answers}, {&soft, soft_answers}};
  EXPECT_NEAR(ValidationLogLikelihood(set, posterior, parts), std::log(mean), 1e-10);
  // Not the sum of the parts' log-likelihoods: the expectation is over the joint product.
  EXPECT_GT(std::abs(ValidationLogLikelihood(set, posterior, parts) -
                     ValidationLogLikelihood(set, scale, posterior, scale_answers) -
                     ValidationLogLikelihood(set, soft, posterior, soft_answers)),
            1e-6);
}

TEST(ValidationLogLikelihoodTest, StableWhenEveryLikelihoodUnderflows) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(6, 3, 52));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.01).value();
  Rng rng(3);
  Posterior posterior;
  for (int m = 0; m < 10; ++m) {
    Vector w = rng.UnitVector(3);
    posterior.samples.push_back({w, 0.5, set.MaxRewardGap(w), 0.0});
  }
  std::vector<Answer> validation;
  for (int v = 0; v < 50; ++v) validation.push_back({v % 6, (v + 1) % 6, (v * 7) % 21});
  const double ll = ValidationLogLikelihood(set, model, posterior, validation);
  EXPECT_TRUE(std::isfinite(ll));
  EXPECT_LT(ll, -1000.0);
  // log-mean-exp lies between the max log-likelihood and max - log M.
  double max_l = -INFINITY;
  for (const auto& s : posterior.samples) {
    double l = 0;
    for (const auto& a : validation) {
      l += model.LogProbability(
          a.level, Psi((set.feature(a.p) - set.feature(a.q)).dot(s.w), s.alpha, s.delta));
    }
    max_l = std::max(max_l, l);
  }
  EXPECT_LE(ll, max_l + 1e-9);
  EXPECT_GE(ll, max_l - std::log(10.0) - 1e-9);
}

}  // namespace
}  // namespace scalestudy::learner
