#include "learner/posterior.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "learner/simulated_user.h"
#include "test_util.h"

namespace scalestudy::learner {
namespace {

struct Moments {
  double w0 = 0, w1 = 0, alpha = 0;
};

// E[w] and E[alpha] under f(w, alpha | D) by quadrature over the circle (w = (cos t, sin t))
// and a midpoint grid of alpha in (0, 1], with the exact (untabulated) likelihood; each answer
// under its own model.
Moments QuadratureMoments(const TrajectorySet& set, const std::vector<ModelledAnswer>& answers) {
  const int angles = 2000, alphas = 400;
  std::vector<double> log_density(static_cast<size_t>(angles) * alphas);
  double max_log = -INFINITY;
  for (int i = 0; i < angles; ++i) {
    const double t = 2.0 * std::numbers::pi * i / angles;
    Vector w(2);
    w << std::cos(t), std::sin(t);
    const double delta = set.MaxRewardGap(w);
    for (int j = 0; j < alphas; ++j) {
      const double alpha = (j + 0.5) / alphas;
      double l = 0.0;
      for (const ModelledAnswer& m : answers) {
        const Answer& a = m.answer;
        const double gap = (set.feature(a.p) - set.feature(a.q)).dot(w);
        l += m.model->LogProbability(a.level, Psi(gap, alpha, delta));
      }
      log_density[static_cast<size_t>(i) * alphas + j] = l;
      max_log = std::max(max_log, l);
    }
  }
  Moments m;
  double total = 0.0;
  for (int i = 0; i < angles; ++i) {
    const double t = 2.0 * std::numbers::pi * i / angles;
    for (int j = 0; j < alphas; ++j) {
      const double p = std::exp(log_density[static_cast<size_t>(i) * alphas + j] - max_log);
      total += p;
      m.w0 += p * std::cos(t);
      m.w1 += p * std::sin(t);
      m.alpha += p * (j + 0.5) / alphas;
    }
  }
  m.w0 /= total;
  m.w1 /= total;
  m.alpha /= total;
  return m;
}

class PosteriorQuadratureTest : public ::testing::Test {
 protected:
  PosteriorQuadratureTest() : set_(testing::MakeSet(testing::RandomFeatures(8, 2, 41))) {}

  // How the posterior is drawn: one chain over all the answers, or the server's way, from the
  // prior's draws through one resample-move update per answer.
  enum class Drawn { kByOneChain, kAnswerByAnswer };

  void ExpectMatchesQuadrature(double epsilon, const std::vector<Answer>& answers,
                               Drawn drawn = Drawn::kByOneChain) {
    const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(epsilon), 0.1).value();
    std::vector<ModelledAnswer> modelled;
    for (const Answer& a : answers) modelled.push_back({a, &model});
    ExpectMatchesQuadrature(model, modelled, drawn);
  }
  // `sampler_model` is the sampler's own; each answer says its model.
  void ExpectMatchesQuadrature(const FeedbackModel& sampler_model,
                               const std::vector<ModelledAnswer>& answers,
                               Drawn drawn = Drawn::kByOneChain) {
    const FeedbackModel& model = sampler_model;
    SamplerOptions options;
    options.num_samples = 4000;
    options.thinning = 10;
    options.burn_in = 2000;
    const UniformAlphaPrior prior;
    const PosteriorSampler sampler(set_, model, prior, options);
    Rng rng(2024);
    Posterior posterior;
    if (drawn == Drawn::kByOneChain) {
      posterior = sampler.Sample(answers, rng).value();
    } else {
      posterior = sampler.Sample(std::span<const ModelledAnswer>(), rng).value();
      // Where the previous particles fit the new answer too poorly, the update falls back to a
      // chain; most updates here must not.
      size_t resampled = 0;
      for (size_t k = 1; k <= answers.size(); ++k) {
        posterior = sampler.Sample(std::span(answers).first(k), rng, &posterior).value();
        resampled += posterior.method == SamplingMethod::kResampleMove;
      }
      ASSERT_GE(2 * resampled, answers.size());
    }
    const Moments expected = QuadratureMoments(set_, answers);
    const Vector mean_w = posterior.MeanW();
    // Tolerance: ~4 Monte Carlo standard errors of a chain with ~10% efficiency.
    constexpr double kTolerance = 0.05;
    EXPECT_NEAR(mean_w[0], expected.w0, kTolerance);
    EXPECT_NEAR(mean_w[1], expected.w1, kTolerance);
    EXPECT_NEAR(posterior.MeanAlpha(), expected.alpha, kTolerance);
    EXPECT_GT(posterior.acceptance_rate, 0.05);
    EXPECT_LT(posterior.acceptance_rate, 0.95);
    for (const auto& s : posterior.samples) {
      ASSERT_NEAR(s.w.norm(), 1.0, 1e-9);
      ASSERT_GT(s.alpha, 0.0);
      ASSERT_LE(s.alpha, 1.0);
      // delta is computed in single precision (see posterior.cc).
      ASSERT_NEAR(s.delta, set_.MaxRewardGap(s.w), 1e-6 * s.delta);
    }
  }

  TrajectorySet set_;
};

TEST_F(PosteriorQuadratureTest, MixedScaleAnswersFromASimulatedUser) {
  Vector w_true(2);
  w_true << 0.6, -0.8;
  const SimulatedUser user(set_, w_true, 0.5, 0.1);
  const SliderScale scale = SliderScale::Scale(0.1);
  Rng rng(3);
  std::vector<Answer> answers;
  for (auto [p, q] : {std::pair{0, 1}, {2, 3}, {4, 5}, {6, 7}, {1, 6}}) {
    answers.push_back({p, q, user.AnswerLevel(p, q, scale, rng)});
  }
  ExpectMatchesQuadrature(0.1, answers);
}

TEST_F(PosteriorQuadratureTest, AllAnswersStrongPreference) {
  // All +1 and -1: the likelihood rises towards alpha -> 0.
  ExpectMatchesQuadrature(0.1, {{0, 1, 20}, {2, 3, 0}, {4, 5, 20}});
}

TEST_F(PosteriorQuadratureTest, AllAnswersIndifferent) {
  ExpectMatchesQuadrature(0.1, {{0, 1, 10}, {2, 3, 10}, {4, 5, 10}});
}

TEST_F(PosteriorQuadratureTest, SoftChoiceAnswers) {
  ExpectMatchesQuadrature(1.0, {{0, 1, 2}, {2, 3, 1}, {4, 5, 0}, {6, 7, 2}});
}

// One posterior from answers of two kinds (the paper's pilot learned sigma from both): the scale
// answers' factors use the 21 bins of epsilon = 0.1, the soft choices' the 3 bins of epsilon = 1.
TEST_F(PosteriorQuadratureTest, ScaleAndSoftChoiceAnswersInOnePosterior) {
  const FeedbackModel scale = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const FeedbackModel soft = FeedbackModel::Create(SliderScale::Scale(1.0), 0.1).value();
  Vector w_true(2);
  w_true << -0.3, 0.95;
  const SimulatedUser user(set_, w_true.normalized(), 0.6, 0.1);
  Rng rng(11);
  std::vector<ModelledAnswer> answers;
  for (auto [p, q] : {std::pair{0, 1}, {2, 3}, {4, 5}}) {
    answers.push_back({{p, q, user.AnswerLevel(p, q, scale.scale(), rng)}, &scale});
  }
  for (auto [p, q] : {std::pair{6, 7}, {1, 6}, {3, 4}}) {
    answers.push_back({{p, q, user.AnswerLevel(p, q, soft.scale(), rng)}, &soft});
  }
  std::swap(answers[0], answers[4]);  // interleaved kinds
  ExpectMatchesQuadrature(soft, answers);
}

// Resample-move (the server's update after each answer) targets the same posterior: the same
// checks on the particles after one update per answer, from the prior's exact draws.
TEST_F(PosteriorQuadratureTest, AnswerByAnswerUpdatesOfASimulatedUser) {
  Vector w_true(2);
  w_true << 0.6, -0.8;
  const SimulatedUser user(set_, w_true, 0.5, 0.1);
  const SliderScale scale = SliderScale::Scale(0.1);
  Rng rng(3);
  std::vector<Answer> answers;
  for (auto [p, q] : {std::pair{0, 1}, {2, 3}, {4, 5}, {6, 7}, {1, 6}, {3, 4}, {0, 7}, {2, 5}}) {
    answers.push_back({p, q, user.AnswerLevel(p, q, scale, rng)});
  }
  ExpectMatchesQuadrature(0.1, answers, Drawn::kAnswerByAnswer);
}

TEST_F(PosteriorQuadratureTest, AnswerByAnswerUpdatesStrongPreference) {
  ExpectMatchesQuadrature(0.1, {{0, 1, 20}, {2, 3, 0}, {4, 5, 20}}, Drawn::kAnswerByAnswer);
}

TEST_F(PosteriorQuadratureTest, AnswerByAnswerUpdatesSoftChoice) {
  ExpectMatchesQuadrature(1.0, {{0, 1, 2}, {2, 3, 1}, {4, 5, 0}, {6, 7, 2}},
                          Drawn::kAnswerByAnswer);
}

// Eq. 19 factorises over the answers: the mixed log posterior is the sum of its parts' (the
// uniform alpha prior's log density is 0), and a level is checked against its own answer's model.
TEST_F(PosteriorQuadratureTest, MixedLogPosteriorIsTheSumOfItsKindsAndLevelsAreCheckedPerModel) {
  const FeedbackModel scale = FeedbackModel::Create(SliderScale::Scale(0.1), 0.2).value();
  const FeedbackModel soft = FeedbackModel::Create(SliderScale::Scale(1.0), 0.2).value();
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set_, scale, prior, SamplerOptions{});
  const std::vector<Answer> slider = {{0, 1, 17}, {2, 3, 4}};
  const std::vector<Answer> buttons = {{4, 5, 2}, {6, 7, 0}};
  const std::vector<ModelledAnswer> mixed = {
      {slider[0], &scale}, {buttons[0], &soft}, {slider[1], &scale}, {buttons[1], &soft}};
  const PosteriorSampler soft_sampler(set_, soft, prior, SamplerOptions{});
  Vector w(2);
  w << 0.8, 0.6;
  const std::vector<ModelledAnswer> reordered = {mixed[3], mixed[0], mixed[2], mixed[1]};
  for (double alpha : {0.1, 0.5, 1.0}) {
    const double parts =
        sampler.LogPosterior(slider, w, alpha) + soft_sampler.LogPosterior(buttons, w, alpha);
    EXPECT_NEAR(sampler.LogPosterior(mixed, w, alpha), parts, 1e-9);
    EXPECT_NEAR(sampler.LogPosterior(reordered, w, alpha), parts, 1e-9);  // any order
  }
  Rng rng(1);
  // A slider level (17) under the soft-choice model, which has 3 levels.
  auto bad = sampler.Sample(std::vector<ModelledAnswer>{{slider[0], &soft}}, rng);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("answers[0]: level out of range [0, 3)"), std::string::npos)
      << bad.status().message();
  auto none = sampler.Sample(std::vector<ModelledAnswer>{{slider[0], nullptr}}, rng);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no feedback model"), std::string::npos);
}

class PosteriorSamplerTest : public ::testing::Test {
 protected:
  PosteriorSamplerTest()
      : set_(testing::MakeSet(testing::RandomFeatures(20, 4, 42))),
        model_(FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value()),
        sampler_(set_, model_, prior_, SamplerOptions{}) {}
  TrajectorySet set_;
  FeedbackModel model_;
  UniformAlphaPrior prior_;
  PosteriorSampler sampler_;
};

TEST_F(PosteriorSamplerTest, DeterministicForASeed) {
  const std::vector<Answer> answers = {{0, 1, 15}, {2, 3, 4}};
  Rng a(9), b(9);
  const Posterior pa = sampler_.Sample(answers, a).value();
  const Posterior pb = sampler_.Sample(answers, b).value();
  ASSERT_EQ(pa.samples.size(), 200u);
  for (size_t i = 0; i < pa.samples.size(); ++i) {
    ASSERT_EQ(pa.samples[i].w, pb.samples[i].w);
    ASSERT_EQ(pa.samples[i].alpha, pb.samples[i].alpha);
  }
  EXPECT_EQ(pa.acceptance_rate, pb.acceptance_rate);
}

TEST_F(PosteriorSamplerTest, NoAnswersGivesExactPriorDraws) {
  Rng rng(1);
  SamplerOptions options;
  options.num_samples = 5000;
  const PosteriorSampler sampler(set_, model_, prior_, options);
  const Posterior posterior = sampler.Sample(std::span<const Answer>(), rng).value();
  EXPECT_EQ(posterior.samples.size(), 5000u);
  EXPECT_NEAR(posterior.MeanAlpha(), 0.5, 0.02);
  EXPECT_LT(posterior.MeanW().norm(), 0.05);
}

TEST_F(PosteriorSamplerTest, WarmStartContinuesFromTheLastSampleAndStep) {
  const std::vector<Answer> answers = {{0, 1, 15}};
  Rng rng(4);
  Posterior previous = sampler_.Sample(answers, rng).value();
  previous.step_size = 0.123;
  SamplerOptions options;
  options.burn_in = 0;
  options.thinning = 1;
  options.num_samples = 1;
  options.adapt_step = false;
  options.move_sweeps = 0;  // the chain's warm start, not resample-move
  const PosteriorSampler one_step(set_, model_, prior_, options);
  const Posterior next = one_step.Sample(answers, rng, &previous).value();
  EXPECT_EQ(next.step_size, 0.123);
  // After one MH step the chain is at the warm start or one step of ~0.123 away from it.
  EXPECT_LT((next.samples[0].w - previous.samples.back().w).norm(), 0.123 * 6);
}

TEST_F(PosteriorSamplerTest, RejectsBadAnswersAndOptions) {
  Rng rng(1);
  for (const Answer& bad :
       {Answer{0, 20, 1}, Answer{-1, 2, 1}, Answer{3, 3, 1}, Answer{0, 1, 21}}) {
    auto posterior = sampler_.Sample(std::vector<Answer>{bad}, rng);
    EXPECT_FALSE(posterior.ok());
    if (!posterior.ok()) {
      EXPECT_NE(posterior.status().message().find("answers[0]"), std::string::npos);
    }
  }
  SamplerOptions options;
  options.thinning = 0;
  EXPECT_NE(options.Validate().message().find("thinning"), std::string::npos);
  options = {};
  options.step_size = 0;
  EXPECT_NE(options.Validate().message().find("step_size"), std::string::npos);
  const PosteriorSampler bad_sampler(set_, model_, prior_, options);
  EXPECT_FALSE(bad_sampler.Sample(std::vector<Answer>{{0, 1, 3}}, rng).ok());
}

TEST_F(PosteriorSamplerTest, AdaptationKeepsAcceptanceUsefulAsThePosteriorNarrows) {
  // Many consistent answers from a saturating user (alpha* = 0.25) make the posterior narrow;
  // a fixed step of 0.05 then accepts a few percent at most.
  Vector w_true(4);
  w_true << 0.5, -0.5, 0.5, 0.5;
  const SimulatedUser user(set_, w_true, 0.25, 0.1);
  const SliderScale scale = SliderScale::Scale(0.1);
  Rng rng(8);
  std::vector<Answer> answers;
  for (int k = 0; k < 40; ++k) {
    const int p = rng.UniformInt(20);
    const int q = (p + 1 + rng.UniformInt(19)) % 20;
    answers.push_back({p, q, user.AnswerLevel(p, q, scale, rng)});
  }
  const Posterior adapted = sampler_.Sample(answers, rng).value();
  EXPECT_GT(adapted.acceptance_rate, 0.15);
  EXPECT_LT(adapted.acceptance_rate, 0.5);
}

TEST_F(PosteriorSamplerTest, LogPosteriorIsScaleInvariantInW) {
  const std::vector<Answer> answers = {{0, 1, 15}, {2, 3, 4}};
  Vector w = Vector::Ones(4);
  EXPECT_NEAR(sampler_.LogPosterior(answers, w, 0.3), sampler_.LogPosterior(answers, 7.0 * w, 0.3),
              1e-9);
  EXPECT_EQ(sampler_.LogPosterior(answers, w, 1.5), -INFINITY);
}

TEST(PosteriorSummaryTest, StandardDeviationsAreTheSampleOnesComputedByHand) {
  Posterior posterior;
  const double ws[3][2] = {{1, 0}, {0, 1}, {-1, 0}};
  const double alphas[3] = {0.2, 0.4, 0.9};
  for (int m = 0; m < 3; ++m) {
    PosteriorSample s;
    s.w = Vector(2);
    s.w << ws[m][0], ws[m][1];
    s.alpha = alphas[m];
    posterior.samples.push_back(s);
  }
  // w_0: 1, 0, -1 (mean 0, squares 2, / (M - 1) = 1); w_1: 0, 1, 0 (mean 1/3, squares 6/9);
  // alpha: mean 0.5, squares 0.09 + 0.01 + 0.16.
  EXPECT_NEAR(posterior.StdDevW()[0], 1.0, 1e-12);
  EXPECT_NEAR(posterior.StdDevW()[1], std::sqrt(1.0 / 3.0), 1e-12);
  EXPECT_NEAR(posterior.StdDevAlpha(), std::sqrt(0.13), 1e-12);
  posterior.samples.resize(1);
  EXPECT_EQ(posterior.StdDevW(), Vector::Zero(2));
  EXPECT_EQ(posterior.StdDevAlpha(), 0.0);
}

}  // namespace
}  // namespace scalestudy::learner
