#include "learner/feedback_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

#include "test_util.h"

namespace scalestudy::learner {
namespace {

using testing::NormalPdf;
using testing::Simpson;

FeedbackModel Model(double epsilon, double sigma) {
  return FeedbackModel::Create(SliderScale::Scale(epsilon), sigma).value();
}

// P(mu | psi) by integrating the Gaussian density of psi + nu over mu's rounding bin.
double IntegratedBinMass(const SliderScale& scale, int k, double psi, double sigma) {
  const double lo = std::max(scale.BinLower(k), psi - 12.0 * sigma);
  const double hi = std::min(scale.BinUpper(k), psi + 12.0 * sigma);
  if (hi <= lo) return 0.0;
  return Simpson([&](double x) { return NormalPdf(x - psi, sigma); }, lo, hi, 4000);
}

class FeedbackModelEpsilonTest : public ::testing::TestWithParam<double> {};

TEST_P(FeedbackModelEpsilonTest, MatchesNumericalIntegrationAndSumsToOne) {
  const double epsilon = GetParam();
  for (double sigma : {0.05, 0.1, 0.35, 1.0}) {
    const FeedbackModel model = Model(epsilon, sigma);
    for (double psi : {-1.0, -0.73, -0.2, 0.0, 0.05, 0.5, 0.96, 1.0}) {
      double total = 0.0;
      for (int k = 0; k < model.num_levels(); ++k) {
        const double p = model.Probability(k, psi);
        const double expected = IntegratedBinMass(model.scale(), k, psi, sigma);
        EXPECT_NEAR(p, expected, 1e-9)
            << "eps=" << epsilon << " sigma=" << sigma << " psi=" << psi << " level=" << k;
        total += p;
      }
      EXPECT_NEAR(total, 1.0, 1e-12) << "eps=" << epsilon << " sigma=" << sigma << " psi=" << psi;
    }
  }
}

TEST_P(FeedbackModelEpsilonTest, TablesAgreeWithTheExactModel) {
  const double epsilon = GetParam();
  for (double sigma : {0.1, 0.35}) {
    const FeedbackModel model = Model(epsilon, sigma);
    const ProbabilityTable& table = model.probability_table();
    double max_p_error = 0.0, max_log_error = 0.0, max_entropy_error = 0.0;
    for (double psi = -1.0; psi <= 1.0; psi += 0.000731) {
      // The banded table, read as the information-gain kernel reads it.
      const double x = (psi + 1.0) / table.spacing;
      const int c = std::min(static_cast<int>(x), table.cells - 1);
      const double t = x - c;
      double entropy = 0.0;
      for (int k = 0; k < model.num_levels(); ++k) {
        const double log_p = model.LogProbability(k, psi);
        const double exact = std::exp(log_p);
        entropy -= exact * log_p / std::log(2.0);
        max_log_error =
            std::max(max_log_error, std::abs(model.TabulatedLogProbability(k, psi) - log_p));
        max_p_error = std::max(max_p_error, std::abs(table.Probability(c, t, k) - exact));
      }
      const double tabulated_entropy = table.Entropy(c, t);
      max_entropy_error = std::max(max_entropy_error, std::abs(tabulated_entropy - entropy));
    }
    EXPECT_LT(max_p_error, 5e-5) << "sigma " << sigma;
    EXPECT_LT(max_entropy_error, 2e-4) << "sigma " << sigma;
    EXPECT_LT(max_log_error, 1e-3) << "sigma " << sigma;
    EXPECT_EQ(table.width % 4, 0);
    EXPECT_EQ(table.rows, model.num_levels() < ProbabilityTable::kMaxRowWidth);
  }
}

// Learned sigma: the tables over (psi, log sigma) against the exact erfc model, at sigmas between
// the nodes (and beyond the prior, which clamps). The bounds are the ones feedback_model.h states.
TEST_P(FeedbackModelEpsilonTest, LearnedSigmaTablesAgreeWithTheExactModel) {
  const double epsilon = GetParam();
  const FeedbackModel model =
      FeedbackModel::CreateLearned(SliderScale::Scale(epsilon), SigmaPrior{0.05, 1.0}).value();
  ASSERT_TRUE(model.learns_sigma());
  EXPECT_NEAR(model.sigma(), std::sqrt(0.05), 1e-12);
  double max_log_error = 0.0, max_tail_relative_error = 0.0, max_p_error = 0.0,
         max_entropy_error = 0.0;
  for (double sigma = 0.05; sigma <= 1.0; sigma *= 1.0173) {
    const FeedbackModel::TablesAround around = model.ProbabilityTablesAround(sigma);
    for (double psi = -1.0; psi <= 1.0; psi += 0.00731) {
      double entropy = 0.0, tabulated_entropy = 0.0;
      auto read = [psi](const ProbabilityTable& table, int k, double* h) {
        const double x = (psi + 1.0) / table.spacing;
        const int c = std::min(static_cast<int>(x), table.cells - 1);
        if (h) *h = table.Entropy(c, x - c);
        return table.Probability(c, x - c, k);
      };
      for (int k = 0; k < model.num_levels(); ++k) {
        const double log_p = model.LogProbability(k, psi, sigma);
        const double error = std::abs(model.TabulatedLogProbability(k, psi, sigma) - log_p);
        if (log_p >= -10.0) {
          max_log_error = std::max(max_log_error, error);
        } else {
          max_tail_relative_error = std::max(max_tail_relative_error, error / -log_p);
        }
        const double exact = std::exp(log_p);
        if (exact > 0.0) entropy -= exact * log_p / std::log(2.0);
        double h_lower = 0.0, h_upper = 0.0;
        const double p = (1.0 - around.weight) * read(*around.lower, k, &h_lower) +
                         around.weight * read(*around.upper, k, &h_upper);
        tabulated_entropy = (1.0 - around.weight) * h_lower + around.weight * h_upper;
        max_p_error = std::max(max_p_error, std::abs(p - exact));
      }
      max_entropy_error = std::max(max_entropy_error, std::abs(tabulated_entropy - entropy));
    }
  }
  std::cout << "epsilon " << epsilon << ": log error " << max_log_error << ", tail relative "
            << max_tail_relative_error << ", P error " << max_p_error << ", entropy error "
            << max_entropy_error << "\n";
  EXPECT_LT(max_log_error, 3e-3);
  EXPECT_LT(max_tail_relative_error, 5e-4);
  EXPECT_LT(max_p_error, 1e-3);
  EXPECT_LT(max_entropy_error, 2e-3);
  // The sum is the sum of the entries, and a sigma outside the prior reads the nearest end.
  const std::vector<int> levels = {0, model.num_levels() - 1, model.num_levels() / 2};
  const Eigen::ArrayXd psi = (Eigen::ArrayXd(3) << -0.4, 0.3, 0.95).finished();
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) sum += model.TabulatedLogProbability(levels[k], psi[k], 0.27);
  EXPECT_NEAR(model.SumTabulatedLogProbability(levels, psi, 0.27), sum, 1e-9);
  EXPECT_DOUBLE_EQ(model.TabulatedLogProbability(1, 0.2, 5.0),
                   model.TabulatedLogProbability(1, 0.2, 1.0));
}

TEST(FeedbackModelTest, RejectsABadSigmaPrior) {
  for (const SigmaPrior bad : {SigmaPrior{0.0, 1.0}, SigmaPrior{0.5, 0.5}, SigmaPrior{0.2, 101.0}})
    EXPECT_FALSE(FeedbackModel::CreateLearned(SliderScale::Scale(0.1), bad).ok());
}

INSTANTIATE_TEST_SUITE_P(PaperSteps, FeedbackModelEpsilonTest,
                         ::testing::Values(0.05, 0.1, 0.25, 0.5, 1.0, 2.0));

TEST(FeedbackModelTest, LogProbabilityIsFiniteAndAccurateInTheTails) {
  const FeedbackModel model = Model(0.1, 0.01);
  // Where a bin's mass is still a representable double (z down to about -37), the log agrees
  // with the log of the direct difference of erfc-based cdfs, across the asymptotic branch.
  auto cdf = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  // Level 0's bin ends at -0.95: psi = -0.645 .. -0.59 puts it 30.5 .. 36 sigma away; level 20
  // likewise from the top; level 5 (bin [-0.55, -0.45)) at psi = -0.2 has z in [-35, -25].
  const std::pair<int, double> cases[] = {{0, -0.645}, {0, -0.625}, {0, -0.605}, {0, -0.59},
                                          {20, 0.645}, {20, 0.61},  {5, -0.2}};
  for (const auto& [k, psi] : cases) {
    const double a = (model.scale().BinLower(k) - psi) / 0.01;
    const double b = (model.scale().BinUpper(k) - psi) / 0.01;
    const double direct =
        std::log(std::isinf(b) ? cdf(-a) : cdf(b) - (std::isinf(a) ? 0.0 : cdf(a)));
    ASSERT_TRUE(std::isfinite(direct)) << k << " " << psi;
    EXPECT_NEAR(model.LogProbability(k, psi) / direct, 1.0, 1e-9) << k << " " << psi;
  }
  // psi = 1 answering -1: a 195-sigma miss. The mass (~e^-19000) is not representable, but its
  // log is finite and matches the Gaussian tail's leading term, whose relative error is 1/z^2.
  const double log_p = model.LogProbability(0, 1.0);
  EXPECT_TRUE(std::isfinite(log_p));
  const double z = (-0.95 - 1.0) / 0.01;
  EXPECT_NEAR(log_p, -0.5 * z * z - std::log(-z * std::sqrt(2 * M_PI)), 2.0 / (z * z));
  // Where it is representable it agrees with log of the direct difference of cdfs.
  const FeedbackModel wide = Model(0.1, 0.1);
  const double direct = std::log(cdf((-0.05 - 0.8) / 0.1) - cdf((-0.15 - 0.8) / 0.1));
  EXPECT_NEAR(wide.LogProbability(9, 0.8), direct, 1e-9);
}

TEST(FeedbackModelTest, EndBinsAreOpenEnded) {
  // The reference code's end bins are P(x <= -1) and P(x >= 1), summing to 0.81 at psi = 1;
  // the rounding bins put all of the mass above 0.95 on the top level.
  const FeedbackModel model = Model(0.1, 0.1);
  EXPECT_NEAR(model.Probability(20, 1.0), 0.5 * std::erfc(-0.5 / std::sqrt(2.0)), 1e-12);
  const FeedbackModel soft = Model(1.0, 0.1);
  EXPECT_NEAR(soft.Probability(2, 1.0), 1.0 - 0.5 * std::erfc(5.0 / std::sqrt(2.0)), 1e-12);
}

TEST(FeedbackModelTest, RejectsBadSigma) {
  for (double sigma : {0.0, -1.0, 1e-5, 1000.0, std::nan("")}) {
    auto model = FeedbackModel::Create(SliderScale::Scale(0.1), sigma);
    EXPECT_FALSE(model.ok());
    if (!model.ok()) {
      EXPECT_NE(model.status().message().find("sigma"), std::string::npos);
    }
  }
}

TEST(PsiTest, FollowsEquationSevenAndNeverDividesByZero) {
  EXPECT_DOUBLE_EQ(Psi(0.5, 1.0, 2.0), 0.25);
  EXPECT_DOUBLE_EQ(Psi(-0.5, 0.5, 2.0), -0.5);
  EXPECT_DOUBLE_EQ(Psi(1.5, 0.5, 2.0), 1.0);  // saturates at alpha * delta
  EXPECT_DOUBLE_EQ(Psi(-1.5, 0.5, 2.0), -1.0);
  EXPECT_DOUBLE_EQ(Psi(0.0, 0.5, 0.0), 0.0);          // delta(w) = 0
  EXPECT_DOUBLE_EQ(Psi(1e-300, 1e-300, 1e-10), 1.0);  // alpha -> 0: sign of the gap
  EXPECT_DOUBLE_EQ(Psi(-1e-300, 1e-300, 1e-10), -1.0);
  EXPECT_DOUBLE_EQ(Psi(0.3, 0.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(Psi(0.0, 0.0, 1.0), 0.0);
}

}  // namespace
}  // namespace scalestudy::learner
