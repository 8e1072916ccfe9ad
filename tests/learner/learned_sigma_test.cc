// sigma learned online (the paper's future work): the posterior over (w, alpha, sigma) against
// quadrature, information gain with per-sample sigma against its definition, and sigma recovered
// from a simulated user's answers (the pruned selector against the exhaustive one:
// information_gain_test.cc).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "learner/alpha_prior.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/sigma_prior.h"
#include "learner/simulated_user.h"
#include "test_util.h"

namespace scalestudy::learner {
namespace {

constexpr SigmaPrior kPrior{0.05, 1.0};

FeedbackModel LearnedModel(double epsilon) {
  return FeedbackModel::CreateLearned(SliderScale::Scale(epsilon), kPrior).value();
}

struct SigmaMoments {
  double w0 = 0, w1 = 0, alpha = 0, sigma = 0;
};

// E[w], E[alpha], E[sigma] under f(w, alpha, sigma | D) by a midpoint rule over the circle,
// alpha in (0, 1] and log sigma in [log 0.05, log 1] (the log-uniform prior is uniform there),
// with the exact erfc likelihood of each answer's bins.
SigmaMoments QuadratureSigmaMoments(const TrajectorySet& set,
                                    const std::vector<ModelledAnswer>& answers) {
  const int angles = 360, alphas = 60, sigmas = 48;
  const double lo = std::log(kPrior.min), hi = std::log(kPrior.max);
  std::vector<double> log_density;
  log_density.reserve(static_cast<size_t>(angles) * alphas * sigmas);
  double max_log = -INFINITY;
  for (int i = 0; i < angles; ++i) {
    const double t = 2.0 * std::numbers::pi * i / angles;
    Vector w(2);
    w << std::cos(t), std::sin(t);
    const double delta = set.MaxRewardGap(w);
    for (int j = 0; j < alphas; ++j) {
      const double alpha = (j + 0.5) / alphas;
      for (int s = 0; s < sigmas; ++s) {
        const double sigma = std::exp(lo + (hi - lo) * (s + 0.5) / sigmas);
        double l = 0.0;
        for (const ModelledAnswer& m : answers) {
          const Answer& a = m.answer;
          const double gap = (set.feature(a.p) - set.feature(a.q)).dot(w);
          l += m.model->LogProbability(a.level, Psi(gap, alpha, delta), sigma);
        }
        log_density.push_back(l);
        max_log = std::max(max_log, l);
      }
    }
  }
  SigmaMoments m;
  double total = 0.0;
  size_t index = 0;
  for (int i = 0; i < angles; ++i) {
    const double t = 2.0 * std::numbers::pi * i / angles;
    for (int j = 0; j < alphas; ++j) {
      for (int s = 0; s < sigmas; ++s) {
        const double p = std::exp(log_density[index++] - max_log);
        total += p;
        m.w0 += p * std::cos(t);
        m.w1 += p * std::sin(t);
        m.alpha += p * (j + 0.5) / alphas;
        m.sigma += p * std::exp(lo + (hi - lo) * (s + 0.5) / sigmas);
      }
    }
  }
  m.w0 /= total;
  m.w1 /= total;
  m.alpha /= total;
  m.sigma /= total;
  return m;
}

TEST(LearnedSigmaTest, PosteriorMatchesQuadratureWithScaleAndSoftChoiceAnswers) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(8, 2, 41));
  const FeedbackModel scale = LearnedModel(0.1);
  const FeedbackModel soft = LearnedModel(1.0);
  Vector w_true(2);
  w_true << 0.6, -0.8;
  const SimulatedUser user(set, w_true, 0.5, 0.3);
  Rng rng(5);
  std::vector<ModelledAnswer> answers;
  for (auto [p, q] : {std::pair{0, 1}, {2, 3}, {4, 5}, {6, 7}, {1, 6}, {0, 3}}) {
    answers.push_back({{p, q, user.AnswerLevel(p, q, scale.scale(), rng)}, &scale});
  }
  for (auto [p, q] : {std::pair{2, 5}, {3, 7}}) {
    answers.push_back({{p, q, user.AnswerLevel(p, q, soft.scale(), rng)}, &soft});
  }
  SamplerOptions options;
  options.num_samples = 4000;
  options.thinning = 10;
  options.burn_in = 2000;
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, scale, prior, options);
  Rng chain(2024);
  const Posterior posterior = sampler.Sample(answers, chain).value();
  const SigmaMoments expected = QuadratureSigmaMoments(set, answers);
  ASSERT_TRUE(posterior.learns_sigma());
  // ~4 Monte Carlo standard errors of a chain with ~10% efficiency.
  EXPECT_NEAR(posterior.MeanW()[0], expected.w0, 0.05);
  EXPECT_NEAR(posterior.MeanW()[1], expected.w1, 0.05);
  EXPECT_NEAR(posterior.MeanAlpha(), expected.alpha, 0.05);
  EXPECT_NEAR(posterior.MeanSigma(), expected.sigma, 0.03);
  EXPECT_GT(posterior.StdDevSigma(), 0.0);
  EXPECT_GT(posterior.acceptance_rate, 0.05);
  for (const PosteriorSample& s : posterior.samples) {
    ASSERT_GE(s.sigma, kPrior.min);
    ASSERT_LE(s.sigma, kPrior.max);
  }
  std::cout << "E[sigma | D]: chain " << posterior.MeanSigma() << ", quadrature " << expected.sigma
            << "\n";
}

TEST(LearnedSigmaTest, NoAnswersDrawTheLogUniformPriorAndTheLogPosteriorAddsIt) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(8, 3, 7));
  const FeedbackModel model = LearnedModel(0.1);
  const UniformAlphaPrior prior;
  SamplerOptions options;
  options.num_samples = 4000;
  const PosteriorSampler sampler(set, model, prior, options);
  Rng rng(3);
  const Posterior draws = sampler.Sample(std::vector<Answer>{}, rng).value();
  double mean_log = 0.0;
  for (const PosteriorSample& s : draws.samples) mean_log += std::log(s.sigma);
  mean_log /= static_cast<double>(draws.samples.size());
  // Uniform on [log 0.05, 0] has mean log(0.05) / 2 and s.d. 3 / sqrt(12) = 0.86.
  EXPECT_NEAR(mean_log, std::log(0.05) / 2.0, 4 * 0.865 / std::sqrt(4000.0));
  // The log posterior is the exact-per-table likelihood at that sigma; outside the prior, -inf.
  const std::vector<Answer> answers = {{0, 1, 17}, {2, 3, 4}};
  Vector w(3);
  w << 0.3, -0.5, 0.8;
  const double gap0 = (set.feature(0) - set.feature(1)).dot(w.normalized());
  const double gap1 = (set.feature(2) - set.feature(3)).dot(w.normalized());
  const double delta = set.MaxRewardGap(w.normalized());
  for (double sigma : {0.07, 0.35, 0.9}) {
    const double exact = model.LogProbability(17, Psi(gap0, 0.4, delta), sigma) +
                         model.LogProbability(4, Psi(gap1, 0.4, delta), sigma);
    EXPECT_NEAR(sampler.LogPosterior(answers, w, 0.4, sigma), exact, 6e-3) << sigma;
  }
  EXPECT_EQ(sampler.LogPosterior(answers, w, 0.4, 1.5), -INFINITY);
  EXPECT_EQ(sampler.LogPosterior(answers, w, 0.4, 0.01), -INFINITY);
}

TEST(LearnedSigmaTest, AnswersMustAllLearnSigmaWithTheSamePrior) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(8, 2, 41));
  const FeedbackModel learned = LearnedModel(0.1);
  const FeedbackModel other =
      FeedbackModel::CreateLearned(SliderScale::Scale(1.0), SigmaPrior{0.1, 1.0}).value();
  const FeedbackModel fixed = FeedbackModel::Create(SliderScale::Scale(1.0), 0.35).value();
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, learned, prior, SamplerOptions{});
  Rng rng(1);
  for (const FeedbackModel* model : {&other, &fixed}) {
    auto bad = sampler.Sample(std::vector<ModelledAnswer>{{{0, 1, 2}, model}}, rng);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.status().message().find("answers[0]: its model must learn sigma"),
              std::string::npos)
        << bad.status().message();
  }
  const PosteriorSampler fixed_sampler(set, fixed, prior, SamplerOptions{});
  auto bad = fixed_sampler.Sample(std::vector<ModelledAnswer>{{{0, 1, 2}, &learned}}, rng);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("learns sigma, the sampler's does not"), std::string::npos);
}

// A posterior whose samples carry sigmas spread over the prior.
Posterior WithSigmas(Posterior posterior, std::uint64_t seed) {
  Rng rng(seed);
  for (PosteriorSample& s : posterior.samples) s.sigma = std::exp(kPrior.SampleLog(rng));
  return posterior;
}

TEST(LearnedSigmaTest, InformationGainUsesEachSamplesSigma) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(6, 3, 21));
  for (double epsilon : {0.05, 0.1, 1.0}) {  // bands (41 levels), rows, soft choice
    const FeedbackModel model = LearnedModel(epsilon);
    const Posterior posterior = WithSigmas(testing::RandomPosterior(set, 40, 11), 4);
    double largest_difference = 0.0;
    for (int p = 0; p < set.size(); ++p) {
      for (int q = 0; q < set.size(); ++q) {
        if (p == q) continue;
        const double expected = testing::BruteForceMutualInformation(set, model, posterior, p, q);
        EXPECT_NEAR(InformationGain(set, model, posterior, p, q), expected, 3e-3)
            << "epsilon " << epsilon << " pair " << p << "," << q;
        // The same samples at one fixed sigma give another value: sigma is really per sample.
        Posterior fixed = posterior;
        for (PosteriorSample& s : fixed.samples) s.sigma = 0.05;
        largest_difference = std::max(
            largest_difference,
            std::abs(testing::BruteForceMutualInformation(set, model, fixed, p, q) - expected));
      }
    }
    EXPECT_GT(largest_difference, 0.05) << epsilon;
  }
}

// 60 random scale answers of a user with sigma 0.1 and of one with 0.6 (alpha* = 0.5): the
// posterior mean of sigma lands near each truth, and their intervals do not overlap.
TEST(LearnedSigmaTest, RecoversTheNoiseOfASimulatedUser) {
  const TrajectorySet set = testing::MakeSet(testing::RandomFeatures(30, 4, 8));
  const FeedbackModel model = LearnedModel(0.1);
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  Vector w_true(4);
  w_true << 0.5, -0.5, 0.5, 0.5;
  double means[2];
  for (int u = 0; u < 2; ++u) {
    const double sigma = u == 0 ? 0.1 : 0.6;
    const SimulatedUser user(set, w_true, 0.5, sigma);
    Rng rng(40 + u);
    std::vector<Answer> answers;
    for (int k = 0; k < 60; ++k) {
      const int p = rng.UniformInt(set.size()),
                q = (p + 1 + rng.UniformInt(set.size() - 1)) % set.size();
      answers.push_back({p, q, user.AnswerLevel(p, q, model.scale(), rng)});
    }
    const Posterior posterior = sampler.Sample(answers, rng).value();
    means[u] = posterior.MeanSigma();
    EXPECT_NEAR(std::log(means[u]), std::log(sigma), std::log(1.5)) << "true sigma " << sigma;
    EXPECT_LT(posterior.StdDevSigma(), 0.5 * sigma) << "true sigma " << sigma;
  }
  EXPECT_LT(means[0] * 2.0, means[1]);
}

}  // namespace
}  // namespace scalestudy::learner
