#include <gtest/gtest.h>

#include <cmath>

#include "information_gain_kernel.h"
#include "learner/alpha_prior.h"
#include "learner/query_selection.h"
#include "learner/simulated_user.h"
#include "test_util.h"

namespace scalestudy::learner {
namespace {

using testing::BruteForceMutualInformation;
using testing::RandomPosterior;

class InformationGainTest : public ::testing::TestWithParam<double> {
 protected:
  InformationGainTest()
      : set_(testing::MakeSet(testing::RandomFeatures(6, 3, 21))),
        model_(FeedbackModel::Create(SliderScale::Scale(GetParam()), 0.1).value()) {}
  TrajectorySet set_;
  FeedbackModel model_;
};

TEST_P(InformationGainTest, MatchesBruteForceMutualInformation) {
  const Posterior posterior = RandomPosterior(set_, 40, 11);
  for (int p = 0; p < set_.size(); ++p) {
    for (int q = 0; q < set_.size(); ++q) {
      if (p == q) continue;
      const double expected = BruteForceMutualInformation(set_, model_, posterior, p, q);
      EXPECT_NEAR(InformationGain(set_, model_, posterior, p, q), expected, 1e-4)
          << "pair " << p << "," << q;
    }
  }
}

TEST_P(InformationGainTest, SelectorPicksTheBruteForceArgmax) {
  const Posterior posterior = RandomPosterior(set_, 60, 5);
  double best = -1.0;
  std::pair<int, int> best_pair;
  for (int p = 0; p < set_.size(); ++p) {
    for (int q = p + 1; q < set_.size(); ++q) {
      const double mi = BruteForceMutualInformation(set_, model_, posterior, p, q);
      if (mi > best) best = mi, best_pair = {p, q};
    }
  }
  auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set_, model_);
  Rng rng(1);
  const Query query = selector->Select(posterior, rng).value();
  EXPECT_NEAR(query.score, best, 1e-4);
  // The chosen pair is optimal up to the table's accuracy.
  EXPECT_NEAR(BruteForceMutualInformation(set_, model_, posterior, query.p, query.q), best, 2e-4);
  EXPECT_LT(query.p, query.q);
}

TEST_P(InformationGainTest, IdenticalTrajectoriesGiveZeroAndGainIsBounded) {
  Matrix features = testing::RandomFeatures(5, 3, 22);
  features.row(4) = features.row(1);
  const TrajectorySet set = testing::MakeSet(features);
  const Posterior posterior = RandomPosterior(set, 100, 9);
  EXPECT_NEAR(InformationGain(set, model_, posterior, 1, 4), 0.0, 1e-5);
  for (int p = 0; p < set.size(); ++p) {
    for (int q = p + 1; q < set.size(); ++q) {
      const double ig = InformationGain(set, model_, posterior, p, q);
      EXPECT_GE(ig, 0.0);
      EXPECT_LE(ig, std::log2(model_.num_levels()) + 1e-9);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Steps, InformationGainTest, ::testing::Values(0.05, 0.1, 0.25, 1.0, 2.0));

TEST(InformationGainSelectorTest, CandidateSubsetAndErrors) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(8, 2, 23));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const Posterior posterior = RandomPosterior(set, 50, 2);
  std::vector<std::pair<int, int>> candidates = {{3, 1}, {0, 7}, {5, 6}};
  double best = -1;
  std::pair<int, int> best_pair;
  for (auto [p, q] : candidates) {
    const double ig = InformationGain(set, model, posterior, p, q);
    if (ig > best) best = ig, best_pair = {p, q};
  }
  Rng rng(1);
  const Query query = CreateQuerySelector(QueryStrategy::kInformationGain, set, model, candidates)
                          ->Select(posterior, rng)
                          .value();
  EXPECT_EQ(std::pair(query.p, query.q), best_pair);
  EXPECT_DOUBLE_EQ(query.score, best);

  auto bad = CreateQuerySelector(QueryStrategy::kInformationGain, set, model,
                                 std::vector<std::pair<int, int>>{{2, 2}});
  EXPECT_FALSE(bad->Select(posterior, rng).ok());
  EXPECT_FALSE(CreateQuerySelector(QueryStrategy::kInformationGain, set, model)
                   ->Select(Posterior{}, rng)
                   .ok());
}

// The bound the all-pairs selector prunes with: I(mu; m) <= 1/2 log2(1 + Var(psi) / sigma^2), for
// the brute-force mutual information (exact model) and the kernel's tabulated score.
TEST(InformationGainBoundTest, GaussianChannelBoundHolds) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(12, 3, 41));
  int tight = 0;
  for (double epsilon : {0.1, 0.5, 1.0, 2.0}) {
    for (double sigma : {0.02, 0.1, 0.35, 1.0}) {
      const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(epsilon), sigma).value();
      const Posterior posterior = RandomPosterior(set, 50, 3);
      internal::InformationGainKernel kernel(set, model, posterior);
      for (int p = 0; p < set.size(); ++p) {
        for (int q = p + 1; q < set.size(); ++q) {
          const double bound = 0.5 * std::log2(1.0 + kernel.PsiVariance(p, q) / (sigma * sigma));
          const double exact = BruteForceMutualInformation(set, model, posterior, p, q);
          EXPECT_LE(exact, bound + 1e-9) << epsilon << " " << sigma << " " << p << "," << q;
          EXPECT_LE(kernel.Score(p, q), bound + 1e-4) << epsilon << " " << sigma;
          tight += bound - exact < 0.05;
        }
      }
    }
  }
  EXPECT_GT(tight, 0);  // the bound is close for some pairs (it is what makes pruning pay)
}

// The O(d) bound checked before Var(psi): the variance of the unclipped psi, from the
// covariance of the z_m = w_m / (alpha_m delta_m), must be at least the kernel's Var(psi) for
// every pair: random samples, the prior's draws, a posterior narrowed by answers, one sample
// repeated (a zero covariance), alphas near 0 (huge z), features with a large common offset.
TEST(InformationGainBoundTest, TheRowBoundIsAtLeastTheVarianceOfPsi) {
  const Matrix features = testing::RandomFeatures(30, 4, 17);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const UniformAlphaPrior prior;
  int pairs = 0, tight = 0;
  for (const double offset : {0.0, 1e4}) {
    const TrajectorySet set = testing::MakeSet((features.array() + offset).matrix());
    SamplerOptions options;
    options.num_samples = 100;
    const PosteriorSampler sampler(set, model, prior, options);
    Rng rng(3);
    const SimulatedUser user(set, Vector::Unit(4, 1), 0.5, 0.1);
    std::vector<Answer> answers;
    for (int k = 0; k < 12; ++k) {
      const int p = rng.UniformInt(30), q = (p + 1 + rng.UniformInt(29)) % 30;
      answers.push_back({p, q, user.AnswerLevel(p, q, model.scale(), rng)});
    }
    Posterior repeated = sampler.Sample(answers, rng).value();
    for (PosteriorSample& s : repeated.samples) s = repeated.samples[0];
    Posterior tiny_alphas = RandomPosterior(set, 60, 5);
    for (size_t m = 0; m < tiny_alphas.samples.size(); m += 3) tiny_alphas.samples[m].alpha = 1e-7;
    const Posterior posteriors[] = {RandomPosterior(set, 60, 4),
                                    sampler.Sample(std::vector<Answer>{}, rng).value(),
                                    sampler.Sample(answers, rng).value(), repeated, tiny_alphas};
    for (const Posterior& posterior : posteriors) {
      internal::InformationGainKernel kernel(set, model, posterior);
      for (int p = 0; p < set.size(); ++p) {
        kernel.BoundRow(p);
        for (int q = p + 1; q < set.size(); ++q, ++pairs) {
          const double variance = kernel.PsiVariance(p, q);
          ASSERT_GE(kernel.row_bounds()[q], variance) << p << "," << q << " offset " << offset;
          tight += kernel.row_bounds()[q] <= 1.1 * variance + 1e-9;
        }
      }
    }
  }
  EXPECT_EQ(pairs, 2 * 5 * 435);
  EXPECT_GT(tight, 435);  // close for many pairs: what lets it skip their Var(psi)
}

// The all-pairs selector prunes pairs by the Gaussian-channel bound; scoring every pair through
// the candidate list (no pruning) must give the same query and score, for wide posteriors (the
// prior) and narrow ones (after many answers), fine and coarse scales, low and high noise.
// With a fixed sigma and with sigma learned (per-sample sigma, the weaker bound of
// query_selection.cc).
TEST(InformationGainSelectorTest, PruningGivesTheExhaustiveResult) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(40, 4, 31));
  std::vector<std::pair<int, int>> all;
  for (int p = 0; p < set.size(); ++p)
    for (int q = p + 1; q < set.size(); ++q) all.emplace_back(p, q);
  const UniformAlphaPrior prior;
  int cases = 0;
  for (double epsilon : {0.1, 1.0}) {
    for (double sigma : {0.05, 0.35, 0.0}) {  // 0: learned, the user's noise 0.2
      const SliderScale scale = SliderScale::Scale(epsilon);
      const FeedbackModel model = sigma > 0.0
                                      ? FeedbackModel::Create(scale, sigma).value()
                                      : FeedbackModel::CreateLearned(scale, {0.05, 1.0}).value();
      const auto pruned = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
      const auto exhaustive = CreateQuerySelector(QueryStrategy::kInformationGain, set, model, all);
      SamplerOptions options;
      options.num_samples = 100;
      options.burn_in = 200;
      options.thinning = 5;
      const PosteriorSampler sampler(set, model, prior, options);
      const SimulatedUser user(set, Vector::Unit(4, 0) + 0.5 * Vector::Unit(4, 2), 0.6,
                               sigma > 0.0 ? sigma : 0.2);
      Rng rng(7);
      std::vector<Answer> answers;
      for (int k = 0; k <= 24; ++k) {
        if (k % 8 == 0) {
          const Posterior posterior = sampler.Sample(answers, rng).value();
          ASSERT_EQ(posterior.learns_sigma(), sigma == 0.0);
          Rng a(1), b(1);
          const Query fast = pruned->Select(posterior, a).value();
          const Query full = exhaustive->Select(posterior, b).value();
          EXPECT_EQ(std::minmax(fast.p, fast.q), std::minmax(full.p, full.q))
              << "epsilon " << epsilon << " sigma " << sigma << " after " << k << " answers";
          EXPECT_EQ(fast.score, full.score);
          ++cases;
        }
        const int p = rng.UniformInt(set.size()),
                  q = (p + 1 + rng.UniformInt(set.size() - 1)) % set.size();
        answers.push_back({p, q, user.AnswerLevel(p, q, model.scale(), rng)});
      }
    }
  }
  EXPECT_EQ(cases, 24);
}

TEST(InformationGainSelectorTest, TiesGoToTheSmallestPair) {
  // Four identical trajectories: every pair scores 0.
  Matrix features(4, 2);
  features.setOnes();
  const TrajectorySet set = testing::MakeSet(features);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(1.0), 0.1).value();
  Rng rng(1);
  const Query query = CreateQuerySelector(QueryStrategy::kInformationGain, set, model)
                          ->Select(RandomPosterior(set, 10, 1), rng)
                          .value();
  EXPECT_EQ(query.p, 0);
  EXPECT_EQ(query.q, 1);
}

TEST(QueryStrategyTest, NamesRoundTrip) {
  for (auto s :
       {QueryStrategy::kInformationGain, QueryStrategy::kMaxRegret, QueryStrategy::kRandom}) {
    EXPECT_EQ(ParseQueryStrategy(ToString(s)).value(), s);
  }
  EXPECT_FALSE(ParseQueryStrategy("entropy").ok());
}

}  // namespace
}  // namespace scalestudy::learner

namespace scalestudy::learner {
namespace {

// Differences and delta(w) do not depend on a common offset of the features; the
// single-precision kernel must not either.
TEST(InformationGainRobustnessTest, LargeFeatureOffsetsDoNotChangeTheGain) {
  const Matrix features = testing::RandomFeatures(6, 3, 24);
  const TrajectorySet set = testing::MakeSet(features);
  const TrajectorySet shifted = testing::MakeSet(features.array() + 1e6);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const Posterior posterior = testing::RandomPosterior(set, 50, 3);
  for (int p = 0; p < 6; ++p) {
    for (int q = p + 1; q < 6; ++q) {
      EXPECT_NEAR(InformationGain(shifted, model, posterior, p, q),
                  InformationGain(set, model, posterior, p, q), 1e-5);
    }
  }
  EXPECT_EQ(InformationGain(set, model, Posterior{}, 0, 1), 0.0);
}

}  // namespace
}  // namespace scalestudy::learner
