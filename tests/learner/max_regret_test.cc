#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "learner/query_selection.h"
#include "test_util.h"

namespace scalestudy::learner {
namespace {

Posterior SamplesWithDensities(const TrajectorySet& set, int m, std::uint64_t seed) {
  Posterior posterior = testing::RandomPosterior(set, m, seed);
  Rng rng(seed + 1);
  for (auto& s : posterior.samples) s.log_posterior = -5.0 * rng.Uniform();
  return posterior;
}

// Eq. 14 evaluated directly: over all sample pairs, f_i f_j (R(w_i, w_j) + R(w_j, w_i)) with
// R(w, w') = phi(rho(w')) . w' - phi(rho(w)) . w' (eq. 3).
TEST(MaxRegretTest, MatchesEquationFourteenByBruteForce) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(15, 3, 31));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const Posterior posterior = SamplesWithDensities(set, 30, 4);
  auto regret = [&](const Vector& w, const Vector& w_prime) {
    return set.feature(set.Optimal(w_prime)).dot(w_prime) -
           set.feature(set.Optimal(w)).dot(w_prime);
  };
  double best = -1.0;
  std::set<int> best_pair;
  for (size_t i = 0; i < posterior.samples.size(); ++i) {
    for (size_t j = 0; j < posterior.samples.size(); ++j) {
      const auto& a = posterior.samples[i];
      const auto& b = posterior.samples[j];
      const double objective = std::exp(a.log_posterior) * std::exp(b.log_posterior) *
                               (regret(a.w, b.w) + regret(b.w, a.w));
      if (objective > best) best = objective, best_pair = {set.Optimal(a.w), set.Optimal(b.w)};
    }
  }
  Rng rng(1);
  const Query query =
      CreateQuerySelector(QueryStrategy::kMaxRegret, set, model)->Select(posterior, rng).value();
  EXPECT_NE(query.p, query.q);
  EXPECT_EQ((std::set<int>{query.p, query.q}), best_pair);
  double max_density = 0.0;
  for (const auto& s : posterior.samples)
    max_density = std::max(max_density, std::exp(s.log_posterior));
  EXPECT_NEAR(query.score, best / (max_density * max_density), 1e-9);
}

TEST(MaxRegretTest, AlwaysTwoDistinctTrajectoriesEvenWhenEverySampleAgrees) {
  // Trajectory 2 dominates every direction in the positive orthant.
  Matrix features(4, 2);
  features << 0.0, 0.0, 0.5, 0.1, 1.0, 1.0, 0.1, 0.6;
  const TrajectorySet set = testing::MakeSet(features);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  Posterior posterior;
  for (double angle : {0.2, 0.5, 0.8, 1.1}) {
    Vector w(2);
    w << std::cos(angle), std::sin(angle);
    posterior.samples.push_back({w, 0.5, set.MaxRewardGap(w), 0.0});
  }
  Rng rng(1);
  const Query query =
      CreateQuerySelector(QueryStrategy::kMaxRegret, set, model)->Select(posterior, rng).value();
  EXPECT_NE(query.p, query.q);
  EXPECT_TRUE(query.p == 2 || query.q == 2);
  EXPECT_EQ(query.score, 0.0);
}

TEST(MaxRegretTest, SurvivesDensitiesThatUnderflow) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(10, 3, 32));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  Posterior posterior = SamplesWithDensities(set, 20, 8);
  for (auto& s : posterior.samples) s.log_posterior -= 5000.0;  // exp() underflows to 0
  Rng rng(1);
  const Query query =
      CreateQuerySelector(QueryStrategy::kMaxRegret, set, model)->Select(posterior, rng).value();
  Posterior shifted = posterior;
  for (auto& s : shifted.samples) s.log_posterior += 5000.0;
  const Query reference =
      CreateQuerySelector(QueryStrategy::kMaxRegret, set, model)->Select(shifted, rng).value();
  EXPECT_EQ(query.p, reference.p);
  EXPECT_EQ(query.q, reference.q);
  EXPECT_NEAR(query.score, reference.score, 1e-9);
}

TEST(RandomQueryTest, DistinctUniformAndSeeded) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(4, 2, 33));
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(1.0), 0.1).value();
  auto selector = CreateQuerySelector(QueryStrategy::kRandom, set, model);
  Rng a(5), b(5);
  std::map<std::pair<int, int>, int> counts;
  for (int i = 0; i < 12000; ++i) {
    const Query qa = selector->Select(Posterior{}, a).value();
    const Query qb = selector->Select(Posterior{}, b).value();
    ASSERT_EQ(qa.p, qb.p);
    ASSERT_EQ(qa.q, qb.q);
    ASSERT_NE(qa.p, qa.q);
    ++counts[{qa.p, qa.q}];
  }
  EXPECT_EQ(counts.size(), 12u);  // every ordered pair of distinct trajectories
  for (const auto& [pair, n] : counts) EXPECT_NEAR(n, 1000, 150);
}

}  // namespace
}  // namespace scalestudy::learner
