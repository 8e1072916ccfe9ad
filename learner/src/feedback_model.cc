#include "learner/feedback_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace learner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxTableSize = 40001;

// log Phi(z) for the standard normal cdf, accurate in the far lower tail.
double LogNormalCdf(double z) {
  if (z == -kInf) return -kInf;
  if (z < -30.0) {
    // Asymptotic series of Mills' ratio: Phi(z) = phi(z) / |z| (1 - 1/z^2 + 3/z^4 - 15/z^6 ...).
    const double z2 = z * z;
    const double series = 1.0 - 1.0 / z2 + 3.0 / (z2 * z2) - 15.0 / (z2 * z2 * z2);
    return -0.5 * z2 - 0.5 * std::log(2.0 * std::numbers::pi) - std::log(-z) + std::log(series);
  }
  if (z < 5.0) return std::log(0.5 * std::erfc(-z / std::numbers::sqrt2));
  return std::log1p(-0.5 * std::erfc(z / std::numbers::sqrt2));
}

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// log of the standard normal mass of [a, b), a < b, either end possibly infinite.
double LogGaussianMass(double a, double b) {
  if (b <= 0.0) {
    const double log_b = LogNormalCdf(b);
    if (a == -kInf) return log_b;
    return log_b + std::log1p(-std::exp(LogNormalCdf(a) - log_b));
  }
  if (a >= 0.0) return LogGaussianMass(-b, -a);
  return std::log1p(-(NormalCdf(a) + NormalCdf(-b)));
}

double Interpolate(const double* column, int size, double spacing, int stride, double psi) {
  const double x = std::clamp((psi + 1.0) / spacing, 0.0, static_cast<double>(size - 1));
  const int i = std::min(static_cast<int>(x), size - 2);
  const double t = x - i;
  return (1.0 - t) * column[i * stride] + t * column[(i + 1) * stride];
}

}  // namespace

struct FeedbackModel::Tables {
  int log_size = 0;
  double log_spacing = 0.0;
  std::vector<double> log_probability;  // log_size x levels
  ProbabilityTable probability;
};

double Psi(double reward_gap, double alpha, double max_reward_gap) {
  if (!(max_reward_gap > 0.0) || reward_gap == 0.0) return 0.0;
  const double psi = reward_gap / (alpha * max_reward_gap);
  if (std::isnan(psi)) return 0.0;
  return std::clamp(psi, -1.0, 1.0);  // +-inf (alpha * delta underflow) clamps to sign(gap)
}

base::StatusOr<FeedbackModel> FeedbackModel::Create(const SliderScale& scale, double sigma) {
  if (!(sigma >= 1e-3 && sigma <= 100.0)) {
    return base::Status::Error("sigma must be in [0.001, 100], got " + std::to_string(sigma));
  }
  auto tables = std::make_shared<Tables>();
  const int levels = scale.num_levels();
  const FeedbackModel exact(scale, sigma, nullptr);
  auto grid_size = [](double wanted_spacing) {
    return std::min(kMaxTableSize, static_cast<int>(std::ceil(2.0 / wanted_spacing)) + 1);
  };
  auto grid_point = [](int g, int size) {
    return g == size - 1 ? 1.0 : -1.0 + g * 2.0 / (size - 1);
  };

  tables->log_size = grid_size(std::min(5e-4, sigma / 200.0));
  tables->log_spacing = 2.0 / (tables->log_size - 1);
  tables->log_probability.resize(static_cast<size_t>(tables->log_size) * levels);
  for (int g = 0; g < tables->log_size; ++g) {
    for (int k = 0; k < levels; ++k) {
      tables->log_probability[static_cast<size_t>(g) * levels + k] =
          exact.LogProbability(k, grid_point(g, tables->log_size));
    }
  }

  tables->probability = ProbabilityTable::Build(exact);
  return FeedbackModel(scale, sigma, std::move(tables));
}

double FeedbackModel::LogProbability(int level, double psi) const {
  const double a = (scale_.BinLower(level) - psi) / sigma_;
  const double b = (scale_.BinUpper(level) - psi) / sigma_;
  return LogGaussianMass(a, b);
}

double FeedbackModel::Probability(int level, double psi) const {
  return std::exp(LogProbability(level, psi));
}

double FeedbackModel::TabulatedLogProbability(int level, double psi) const {
  return Interpolate(tables_->log_probability.data() + level, tables_->log_size,
                     tables_->log_spacing, num_levels(), psi);
}

double FeedbackModel::SumTabulatedLogProbability(
    std::span<const int> levels, const Eigen::Ref<const Eigen::ArrayXd>& psi) const {
  const Tables& t = *tables_;
  const Eigen::ArrayXd position = (psi + 1.0) * (1.0 / t.log_spacing);
  const int last_cell = t.log_size - 2;
  const int stride = num_levels();
  const double* table = t.log_probability.data();
  double sum = 0.0;
  for (Eigen::Index k = 0; k < psi.size(); ++k) {
    const int cell = std::min(static_cast<int>(position[k]), last_cell);
    const double fraction = position[k] - cell;
    const double* left = table + static_cast<size_t>(cell) * stride + levels[k];
    sum += left[0] + fraction * (left[stride] - left[0]);
  }
  return sum;
}

const ProbabilityTable& FeedbackModel::probability_table() const { return tables_->probability; }

}  // namespace learner
