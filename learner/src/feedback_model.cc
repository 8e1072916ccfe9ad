#include "learner/feedback_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace scalestudy::learner {
namespace internal {

// log P(mu_k | psi) on a uniform psi grid over [-1, 1]: size x levels, row-major by grid point.
struct LogTable {
  int size = 0;
  double spacing = 0.0;
  std::vector<double> values;

  double At(int level, int levels, double psi) const {
    const double x = std::clamp((psi + 1.0) / spacing, 0.0, static_cast<double>(size - 1));
    const int i = std::min(static_cast<int>(x), size - 2);
    const double t = x - i;
    const double* left = values.data() + static_cast<size_t>(i) * levels + level;
    return left[0] + t * (left[levels] - left[0]);
  }

  // sum_k At(levels[k], psi[k]) for psi in [-1, 1].
  double Sum(std::span<const int> levels, int stride,
             const Eigen::Ref<const Eigen::ArrayXd>& psi) const {
    const double inverse_spacing = 1.0 / spacing;
    const int last_cell = size - 2;
    const double* table = values.data();
    double sum = 0.0;
    for (Eigen::Index k = 0; k < psi.size(); ++k) {
      const double position = (psi[k] + 1.0) * inverse_spacing;
      const int cell = std::min(static_cast<int>(position), last_cell);
      const double fraction = position - cell;
      const double* left = table + static_cast<size_t>(cell) * stride + levels[k];
      sum += left[0] + fraction * (left[stride] - left[0]);
    }
    return sum;
  }
};

}  // namespace internal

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

// A grid of about `wanted_spacing` over [-1, 1] (at most kMaxTableSize points), filled exactly.
internal::LogTable BuildLogTable(const FeedbackModel& exact, double sigma, double wanted_spacing) {
  internal::LogTable table;
  table.size = std::min(kMaxTableSize, static_cast<int>(std::ceil(2.0 / wanted_spacing)) + 1);
  table.spacing = 2.0 / (table.size - 1);
  const int levels = exact.num_levels();
  table.values.resize(static_cast<size_t>(table.size) * levels);
  for (int g = 0; g < table.size; ++g) {
    const double psi = g == table.size - 1 ? 1.0 : -1.0 + g * table.spacing;
    for (int k = 0; k < levels; ++k)
      table.values[static_cast<size_t>(g) * levels + k] = exact.LogProbability(k, psi, sigma);
  }
  return table;
}

// Learned sigma: the sampler's log tables on sigma nodes kLogNodeStep apart in log sigma, psi
// spacing sigma_node / kNodePsiPoints; information gain's tables on every
// kProbabilityNodeStride-th node.
constexpr double kLogNodeStep = 0.025;
constexpr double kNodePsiPoints = 40.0;
constexpr int kProbabilityNodeStride = 2;

// Where log sigma falls on a node grid: the lower node and the weight of the next one.
struct NodePosition {
  int node;
  double weight;
};
NodePosition Locate(double log_sigma, double first, double step, int nodes) {
  const double x = std::clamp((log_sigma - first) / step, 0.0, static_cast<double>(nodes - 1));
  const int node = std::min(static_cast<int>(x), nodes - 2);
  return {node, x - node};
}

}  // namespace

struct FeedbackModel::Tables {
  internal::LogTable log;  // at sigma()
  ProbabilityTable probability;
  // Learned sigma: node n is at log sigma = first_log_sigma + n * kLogNodeStep-ish (node_step).
  double first_log_sigma = 0.0;
  double node_step = 1.0;
  std::vector<internal::LogTable> node_log;        // every node (at least 2)
  std::vector<ProbabilityTable> node_probability;  // every kProbabilityNodeStride-th node
  double probability_step = 1.0;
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
  const FeedbackModel exact(scale, sigma, nullptr);
  tables->log = BuildLogTable(exact, sigma, std::min(5e-4, sigma / 200.0));
  tables->probability = ProbabilityTable::Build(exact);
  return FeedbackModel(scale, sigma, std::move(tables));
}

base::StatusOr<FeedbackModel> FeedbackModel::CreateLearned(const SliderScale& scale,
                                                           SigmaPrior prior) {
  if (base::Status status = prior.Validate(); !status.ok()) return status;
  const double first = std::log(prior.min), last = std::log(prior.max);
  // Node counts: the probability nodes every kProbabilityNodeStride log nodes, both ends nodes.
  const int probability_intervals = std::max(
      1, static_cast<int>(std::ceil((last - first) / (kLogNodeStep * kProbabilityNodeStride))));
  const int log_nodes = probability_intervals * kProbabilityNodeStride + 1;
  FeedbackModel model(scale, std::sqrt(prior.min * prior.max), nullptr);
  auto tables = std::make_shared<Tables>();
  tables->log = BuildLogTable(model, model.sigma_, std::min(5e-4, model.sigma_ / 200.0));
  tables->probability = ProbabilityTable::Build(model);
  tables->first_log_sigma = first;
  tables->node_step = (last - first) / (log_nodes - 1);
  tables->probability_step = tables->node_step * kProbabilityNodeStride;
  for (int n = 0; n < log_nodes; ++n) {
    const double node_sigma = std::exp(first + n * tables->node_step);
    tables->node_log.push_back(BuildLogTable(model, node_sigma, node_sigma / kNodePsiPoints));
    if (n % kProbabilityNodeStride == 0)
      tables->node_probability.push_back(ProbabilityTable::Build(model, node_sigma));
  }
  model.tables_ = std::move(tables);
  model.learns_sigma_ = true;
  model.sigma_prior_ = prior;
  return model;
}

double FeedbackModel::LogProbability(int level, double psi) const {
  return LogProbability(level, psi, sigma_);
}

double FeedbackModel::Probability(int level, double psi) const {
  return std::exp(LogProbability(level, psi, sigma_));
}

double FeedbackModel::LogProbability(int level, double psi, double sigma) const {
  const double a = (scale_.BinLower(level) - psi) / sigma;
  const double b = (scale_.BinUpper(level) - psi) / sigma;
  return LogGaussianMass(a, b);
}

double FeedbackModel::Probability(int level, double psi, double sigma) const {
  return std::exp(LogProbability(level, psi, sigma));
}

double FeedbackModel::TabulatedLogProbability(int level, double psi) const {
  return tables_->log.At(level, num_levels(), psi);
}

double FeedbackModel::TabulatedLogProbability(int level, double psi, double sigma) const {
  const Tables& t = *tables_;
  const auto [node, weight] =
      Locate(std::log(sigma), t.first_log_sigma, t.node_step, static_cast<int>(t.node_log.size()));
  const double lower = t.node_log[node].At(level, num_levels(), psi);
  if (weight == 0.0) return lower;
  return lower + weight * (t.node_log[node + 1].At(level, num_levels(), psi) - lower);
}

double FeedbackModel::SumTabulatedLogProbability(std::span<const int> levels,
                                                 const Eigen::Ref<const Eigen::ArrayXd>& psi,
                                                 double sigma) const {
  const Tables& t = *tables_;
  const auto [node, weight] =
      Locate(std::log(sigma), t.first_log_sigma, t.node_step, static_cast<int>(t.node_log.size()));
  const double lower = t.node_log[node].Sum(levels, num_levels(), psi);
  if (weight == 0.0) return lower;
  return lower + weight * (t.node_log[node + 1].Sum(levels, num_levels(), psi) - lower);
}

FeedbackModel::TablesAround FeedbackModel::ProbabilityTablesAround(double sigma) const {
  const Tables& t = *tables_;
  const auto [node, weight] = Locate(std::log(sigma), t.first_log_sigma, t.probability_step,
                                     static_cast<int>(t.node_probability.size()));
  return {&t.node_probability[node], &t.node_probability[node + 1], weight};
}

double FeedbackModel::SumTabulatedLogProbability(
    std::span<const int> levels, const Eigen::Ref<const Eigen::ArrayXd>& psi) const {
  return tables_->log.Sum(levels, num_levels(), psi);
}

const ProbabilityTable& FeedbackModel::probability_table() const { return tables_->probability; }

}  // namespace scalestudy::learner
