// Issue 30 items 1 and 4: after each answer the server's posterior is now updated by
// resample-move from the previous one, not by a new chain of 11000 steps, which changes the
// chosen queries deliberately. This is the test that the change loses nothing: along the same
// answers, both updates' posteriors are compared with a long chain's (the reference), and the
// query each would ask next is scored under the reference.
#include <gtest/gtest.h>

#include <cmath>

#include "learner/example_set.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/simulated_user.h"

namespace scalestudy::learner {
namespace {

struct Errors {
  double w = 0.0;      // |E[w] - E_reference[w]|
  double alpha = 0.0;  // |E[alpha] - E_reference[alpha]|
  double gain = 0.0;   // the next query's information gain under the reference, bits
};

// Means over `users` simulated users x `answers` answers at the paper's settings (N = 200,
// d = 10, M = 200, epsilon = 0.1). Each user answers the queries the chain's posterior asks;
// after each answer both samplers update their own posterior (warm-started from their previous
// one) and a reference chain of 2000 samples x 50 steps is drawn afresh.
std::pair<Errors, Errors> CompareUpdates(const SamplerOptions& candidate, int users, int answers) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, 10, 1);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const UniformAlphaPrior prior;
  SamplerOptions chain_options;
  chain_options.move_sweeps = 0;
  SamplerOptions reference_options = chain_options;
  reference_options.num_samples = 2000;
  reference_options.burn_in = 5000;
  const PosteriorSampler chain(set, model, prior, chain_options);
  const PosteriorSampler updated(set, model, prior, candidate);
  const PosteriorSampler reference(set, model, prior, reference_options);
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  Errors chain_errors, candidate_errors;
  for (int u = 0; u < users; ++u) {
    Rng user_rng(100 + u), chain_rng(7 + u), candidate_rng(7 + u), reference_rng(9 + u);
    const SimulatedUser user(set, user_rng.UnitVector(10), 0.2 + 0.6 * user_rng.Uniform(), 0.1);
    std::vector<Answer> given;
    Posterior by_chain = chain.Sample(given, chain_rng).value();
    Posterior by_candidate = updated.Sample(given, candidate_rng).value();
    for (int k = 0; k < answers; ++k) {
      const Query asked = selector->Select(by_chain, chain_rng).value();
      given.push_back(
          {asked.p, asked.q, user.AnswerLevel(asked.p, asked.q, model.scale(), user_rng)});
      const Posterior truth = reference.Sample(given, reference_rng).value();
      by_chain = chain.Sample(given, chain_rng, &by_chain).value();
      by_candidate = updated.Sample(given, candidate_rng, &by_candidate).value();
      for (auto [posterior, rng, errors] : {std::tuple{&by_chain, &chain_rng, &chain_errors},
                                            {&by_candidate, &candidate_rng, &candidate_errors}}) {
        errors->w += (posterior->MeanW() - truth.MeanW()).norm();
        errors->alpha += std::abs(posterior->MeanAlpha() - truth.MeanAlpha());
        const Query next = selector->Select(*posterior, *rng).value();
        errors->gain += InformationGain(set, model, truth, next.p, next.q);
      }
    }
  }
  for (Errors* errors : {&chain_errors, &candidate_errors}) {
    errors->w /= users * answers;
    errors->alpha /= users * answers;
    errors->gain /= users * answers;
  }
  return {chain_errors, candidate_errors};
}

TEST(ResampleMoveTest, AsAccurateAndAsInformativeAsTheChainAtThePapersSettings) {
  const SamplerOptions defaults;
  const auto [chain, resample_move] = CompareUpdates(defaults, 4, 12);
  RecordProperty("chain", ::testing::PrintToString(std::tuple(chain.w, chain.alpha, chain.gain)));
  RecordProperty("resample_move", ::testing::PrintToString(std::tuple(
                                      resample_move.w, resample_move.alpha, resample_move.gain)));
  EXPECT_LE(resample_move.w, 1.05 * chain.w);
  EXPECT_LE(resample_move.alpha, 1.05 * chain.alpha);
  EXPECT_GE(resample_move.gain, chain.gain - 0.01);
}

// The comparison can tell: with two sweeps the particles barely move away from their copies,
// and the posterior mean is off by more.
TEST(ResampleMoveTest, TheComparisonSeesTooFewSweeps) {
  SamplerOptions two_sweeps;
  two_sweeps.move_sweeps = 2;
  const auto [chain, resample_move] = CompareUpdates(two_sweeps, 2, 12);
  EXPECT_GT(resample_move.w, 1.05 * chain.w);
}

// After one moderate answer the prior's draws are reweighted and moved; after eight strong answers
// at once too few of them fit (their effective size is below min_effective_fraction), and the
// update is a chain, warm-started from the last draw.
TEST(ResampleMoveTest, UpdatesFromThePreviousPosteriorUnlessItFitsTooPoorly) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, 10, 1);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  Rng rng(5);
  const Posterior draws = sampler.Sample(std::vector<Answer>{}, rng).value();
  ASSERT_EQ(draws.method, SamplingMethod::kPriorDraws);
  const std::vector<Answer> one = {{0, 1, 14}};
  const Posterior updated = sampler.Sample(one, rng, &draws).value();
  EXPECT_EQ(updated.method, SamplingMethod::kResampleMove);
  EXPECT_EQ(updated.samples.size(), 200u);
  EXPECT_GT(updated.acceptance_rate, 0.05);
  for (const PosteriorSample& s : updated.samples) {
    ASSERT_NEAR(s.w.norm(), 1.0, 1e-12);
    ASSERT_NEAR(s.log_posterior, sampler.LogPosterior(one, s.w, s.alpha), 1e-9);
  }
  std::vector<Answer> eight;
  for (int k = 0; k < 8; ++k) eight.push_back({2 * k, 2 * k + 1, k % 2 == 0 ? 20 : 0});
  EXPECT_EQ(sampler.Sample(eight, rng, &draws).value().method, SamplingMethod::kChain);
  SamplerOptions always;
  always.min_effective_fraction = 0.0;
  const PosteriorSampler forced(set, model, prior, always);
  EXPECT_EQ(forced.Sample(eight, rng, &draws).value().method, SamplingMethod::kResampleMove);
}

}  // namespace
}  // namespace scalestudy::learner
