#include "information_gain_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scalestudy::learner::internal {
namespace {

// Samples are spread over this many accumulator copies, so that consecutive samples adding into
// the same band do not wait on each other's stores.
constexpr int kLanes = 4;

// A bound on PsiVariance's error in single precision, absolute: E[psi^2] - E[psi]^2 with
// |psi| <= 1, each summed in 8 lanes of M / 8 terms, is within about (M / 8 + 3) unit roundoffs
// (6e-8) of the exact variance; twice that. 4e-6 at M = 200: in bits, below the pruning margin.
double FloatVarianceError(int num_samples) { return 1.2e-7 * (num_samples / 8.0 + 3.0); }

}  // namespace

InformationGainKernel::InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model)
    : set_(set),
      model_(model),
      table_(model.probability_table()),
      centred_(set.features().rowwise() - set.features().colwise().mean()),
      inverse_spacing_(static_cast<float>(1.0 / table_.spacing)),
      padded_levels_(std::max(table_.width, (table_.num_levels + 3) / 4 * 4)) {
  accumulator_.resize(static_cast<size_t>(kLanes) * padded_levels_);
}

InformationGainKernel::InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model,
                                             const Posterior& posterior)
    : InformationGainKernel(set, model) {
  Reset(posterior);
}

void InformationGainKernel::Reset(const Posterior& posterior) {
  const FeedbackModel& model = model_;
  num_samples_ = static_cast<int>(posterior.samples.size());
  const int n = set_.size();
  weights_.resize(set_.dimension(), num_samples_);
  inverse_scale_.resize(num_samples_);
  for (int m = 0; m < num_samples_; ++m) {
    const PosteriorSample& s = posterior.samples[m];
    weights_.col(m) = s.w;
    // psi = gap / (alpha delta) (eq. 7); a zero delta means every gap is 0, so psi = 0.
    const double scale = s.alpha * s.delta;
    inverse_scale_[m] = scale > 0.0 ? static_cast<float>(std::min(1.0 / scale, 1e30)) : 0.0f;
  }
  rewards_double_.resize(n, num_samples_);
  rewards_double_.noalias() = centred_ * weights_;  // N x M
  rewards_.resize(static_cast<size_t>(n) * num_samples_);
  for (int i = 0; i < n; ++i) {
    for (int m = 0; m < num_samples_; ++m) {
      rewards_[static_cast<size_t>(i) * num_samples_ + m] =
          static_cast<float>(rewards_double_(i, m));
    }
  }
  ResetBound();
  cell_.resize(num_samples_);
  t_.resize(num_samples_);
  pair_buffer_.resize(num_samples_);
  side_buffer_.resize(num_samples_);
  around_.clear();
  for (SigmaSide* side : {&lower_, &upper_}) {
    side->blocks.clear();
    side->inverse_spacing.clear();
    side->weight.clear();
    side->last_cell.clear();
  }
  mean_sigma2_ = geometric_mean_sigma2_ = model.sigma() * model.sigma();
  if (model.learns_sigma() && num_samples_ > 0) {
    double sum = 0.0, log_sum = 0.0;
    for (const PosteriorSample& sample : posterior.samples) {
      const double sigma = SigmaOf(sample, model);
      around_.push_back(model.ProbabilityTablesAround(sigma));
      sum += sigma * sigma;
      log_sum += 2.0 * std::log(sigma);
    }
    mean_sigma2_ = sum / num_samples_;
    geometric_mean_sigma2_ = std::exp(log_sum / num_samples_);
    for (SigmaSide* side : {&lower_, &upper_}) {
      const bool upper = side == &upper_;
      for (const FeedbackModel::TablesAround& around : around_) {
        const ProbabilityTable& table = upper ? *around.upper : *around.lower;
        side->blocks.push_back(table.value(0));
        side->inverse_spacing.push_back(static_cast<float>(1.0 / table.spacing));
        side->last_cell.push_back(table.cells - 1);
        side->weight.push_back(static_cast<float>(upper ? around.weight : 1.0 - around.weight));
      }
      side->cell.resize(num_samples_);
      side->t.resize(num_samples_);
    }
  }
}

// Eq. 16 rearranged: I = H(mean_m P(. | psi_m)) - mean_m H(P(. | psi_m)).
double InformationGainKernel::Score(int p, int q) {
  const float* reward_p = rewards_.data() + static_cast<size_t>(p) * num_samples_;
  const float* reward_q = rewards_.data() + static_cast<size_t>(q) * num_samples_;
  std::fill(accumulator_.begin(), accumulator_.end(), 0.0f);
  float entropy_sum = 0.0f;
  const bool learned = !around_.empty();
  if (learned && table_.rows) {
    LocateLearned(reward_p, reward_q);
  } else if (learned) {
    entropy_sum = AccumulateLearned(reward_p, reward_q);
  } else {
    Locate(reward_p, reward_q);
  }
  if (!learned || table_.rows) entropy_sum = AccumulateLocated(learned);
  const float inverse_m = 1.0f / static_cast<float>(num_samples_);
  return std::max(0.0, static_cast<double>(MarginalEntropy() - entropy_sum * inverse_m));
}

// After Locate, or LocateLearned (a learned sigma's table in rows).
float InformationGainKernel::AccumulateLocated(bool learned) {
  switch (learned ? -table_.width : table_.rows ? table_.width : 0) {
    case -4:
      return AccumulateLearnedRows<4>();
    case -8:
      return AccumulateLearnedRows<8>();
    case -12:
      return AccumulateLearnedRows<12>();
    case -16:
      return AccumulateLearnedRows<16>();
    case -20:
      return AccumulateLearnedRows<20>();
    case -24:
      return AccumulateLearnedRows<24>();
    case -28:
      return AccumulateLearnedRows<28>();
    case -32:
      return AccumulateLearnedRows<32>();
    case 4:
      return AccumulateRows<4>();
    case 8:
      return AccumulateRows<8>();
    case 12:
      return AccumulateRows<12>();
    case 16:
      return AccumulateRows<16>();
    case 20:
      return AccumulateRows<20>();
    case 24:
      return AccumulateRows<24>();
    case 28:
      return AccumulateRows<28>();
    case 32:
      return AccumulateRows<32>();
    default:
      return AccumulateBands();
  }
}

float InformationGainKernel::MarginalEntropy() const {
  const float inverse_m = 1.0f / static_cast<float>(num_samples_);
  float marginal_entropy = 0.0f;
  for (int l = 0; l < table_.num_levels; ++l) {
    float sum = 0.0f;
    for (int lane = 0; lane < kLanes; ++lane) sum += accumulator_[lane * padded_levels_ + l];
    const float q_l = sum * inverse_m;
    if (q_l > 0.0f) marginal_entropy -= q_l * std::log2(q_l);
  }
  return marginal_entropy;
}

// z_m with the kernel's own (single-precision) scales, so the bound is on the variance that
// PsiVariance computes.
void InformationGainKernel::ResetBound() {
  const int d = set_.dimension();
  scaled_weights_.resize(d, num_samples_);
  for (int m = 0; m < num_samples_; ++m)
    scaled_weights_.col(m) = weights_.col(m) * static_cast<double>(inverse_scale_[m]);
  mean_scaled_weight_ = scaled_weights_.rowwise().sum() / std::max(num_samples_, 1);
  scaled_weights_.colwise() -= mean_scaled_weight_;  // two passes: no cancellation
  covariance_.resize(d, d);
  covariance_.noalias() = scaled_weights_ * scaled_weights_.transpose();
  covariance_ /= std::max(num_samples_, 1);
  // C + r I with r = 1e-10 trace(C) is positive definite, and r exceeds the Cholesky factor's
  // backward error (about d machine epsilons times |C| <= trace(C)): |y_p - y_q|^2 with
  // L L' = C + r I then bounds v' C v from above.
  const double ridge = 1e-10 * covariance_.trace() + 1e-300;
  covariance_.diagonal().array() += ridge;
  cholesky_.compute(covariance_);
  bound_slack_ = FloatVarianceError(num_samples_);
  if (!std::isfinite(ridge) || cholesky_.info() != Eigen::Success) {
    bound_slack_ = std::numeric_limits<double>::infinity();  // no bound: every pair is checked
    bound_points_.setZero(set_.size(), d);
    return;
  }
  cholesky_factor_ = cholesky_.matrixL();
  bound_points_.resize(set_.size(), d);
  bound_points_.noalias() = centred_ * cholesky_factor_;
}

// Vectorised over q: one pass over the row per dimension.
void InformationGainKernel::BoundRow(int p) {
  const int n = set_.size();
  row_bounds_.resize(static_cast<size_t>(n));
  const Eigen::Index length = n - p - 1;
  if (length <= 0) return;
  Eigen::Map<Eigen::ArrayXd> row(row_bounds_.data() + p + 1, length);
  row.setZero();
  for (Eigen::Index j = 0; j < bound_points_.cols(); ++j)
    row += (bound_points_.col(j).segment(p + 1, length).array() - bound_points_(p, j)).square();
  row = row * (1.0 + 1e-5) + bound_slack_;
}

// One pass over the samples in 8-float packets (sums of psi and psi^2 kept in registers), the
// tail one by one.
float InformationGainKernel::PsiVariance(int p, int q) const {
  using Packet = Eigen::Array<float, 8, 1>;
  const float* rp = rewards_.data() + static_cast<size_t>(p) * num_samples_;
  const float* rq = rewards_.data() + static_cast<size_t>(q) * num_samples_;
  const float* inverse_scale = inverse_scale_.data();
  Packet sum = Packet::Zero(), sum_squares = Packet::Zero();
  int m = 0;
  for (; m + 8 <= num_samples_; m += 8) {
    const Packet psi = ((Eigen::Map<const Packet>(rp + m) - Eigen::Map<const Packet>(rq + m)) *
                        Eigen::Map<const Packet>(inverse_scale + m))
                           .max(-1.0f)
                           .min(1.0f);
    sum += psi;
    sum_squares += psi * psi;
  }
  float tail = 0.0f, tail_squares = 0.0f;
  for (; m < num_samples_; ++m) {
    const float psi = std::clamp((rp[m] - rq[m]) * inverse_scale[m], -1.0f, 1.0f);
    tail += psi;
    tail_squares += psi * psi;
  }
  const float mean = (sum.sum() + tail) / static_cast<float>(num_samples_);
  const float mean_square = (sum_squares.sum() + tail_squares) / static_cast<float>(num_samples_);
  return std::max(0.0f, mean_square - mean * mean);
}

void InformationGainKernel::Locate(const float* reward_p, const float* reward_q) {
  using Array = Eigen::Array<float, Eigen::Dynamic, 1>;
  const Eigen::Map<const Array> rp(reward_p, num_samples_);
  const Eigen::Map<const Array> rq(reward_q, num_samples_);
  const Eigen::Map<const Array> inverse_scale(inverse_scale_.data(), num_samples_);
  Eigen::ArrayXf& position = pair_buffer_;
  position = (((rp - rq) * inverse_scale).max(-1.0f).min(1.0f) + 1.0f) * inverse_spacing_;
  Eigen::Map<Eigen::ArrayXi> cell(cell_.data(), num_samples_);
  cell = position.cast<int>().min(table_.cells - 1);
  Eigen::Map<Array>(t_.data(), num_samples_) = position - cell.cast<float>();
}

// Fixed-size Eigen arrays: explicit SIMD packets, kept in registers. Two sets of sums halve the
// dependency chain through the additions.
template <int kWidth>
float InformationGainKernel::AccumulateRows() {
  using Row = Eigen::Array<float, kWidth, 1>;
  const float* blocks = table_.value(0);
  const int block_size = table_.block_size;
  const int* cells = cell_.data();
  const float* ts = t_.data();
  Row sum0 = Row::Zero(), sum1 = Row::Zero();
  int m = 0;
  for (; m + 1 < num_samples_; m += 2) {
    const float* a = blocks + static_cast<size_t>(cells[m]) * block_size;
    const float* b = blocks + static_cast<size_t>(cells[m + 1]) * block_size;
    sum0 += Eigen::Map<const Row>(a) + ts[m] * Eigen::Map<const Row>(a + kWidth);
    sum1 += Eigen::Map<const Row>(b) + ts[m + 1] * Eigen::Map<const Row>(b + kWidth);
  }
  if (m < num_samples_) {
    const float* a = blocks + static_cast<size_t>(cells[m]) * block_size;
    sum0 += Eigen::Map<const Row>(a) + ts[m] * Eigen::Map<const Row>(a + kWidth);
  }
  Eigen::Map<Row>(accumulator_.data()) = sum0 + sum1;
  return accumulator_[table_.num_levels];  // the row's entropy slot
}

float InformationGainKernel::AccumulateBands() {
  const int width = table_.width;
  float entropy_sum = 0.0f;
  for (int m = 0; m < num_samples_; ++m) {
    const int c = cell_[m];
    float* out = accumulator_.data() + (m % kLanes) * padded_levels_ + table_.band_start[c];
    const float* value = table_.value(c);
    const float* slope = table_.slope(c);
    for (int j = 0; j < width; ++j) out[j] += value[j] + t_[m] * slope[j];
    entropy_sum += static_cast<float>(table_.Entropy(c, t_[m]));
  }
  return entropy_sum;
}

void InformationGainKernel::LocateLearned(const float* reward_p, const float* reward_q) {
  using Array = Eigen::Array<float, Eigen::Dynamic, 1>;
  using Map = Eigen::Map<const Array>;
  const Map rp(reward_p, num_samples_), rq(reward_q, num_samples_);
  const Map inverse_scale(inverse_scale_.data(), num_samples_);
  Eigen::ArrayXf& shifted = pair_buffer_;
  shifted = ((rp - rq) * inverse_scale).max(-1.0f).min(1.0f) + 1.0f;
  for (SigmaSide* side : {&lower_, &upper_}) {
    Eigen::ArrayXf& position = side_buffer_;
    position = shifted * Map(side->inverse_spacing.data(), num_samples_);
    Eigen::Map<Eigen::ArrayXi> cell(side->cell.data(), num_samples_);
    cell = position.cast<int>().min(
        Eigen::Map<const Eigen::ArrayXi>(side->last_cell.data(), num_samples_));
    Eigen::Map<Array>(side->t.data(), num_samples_) = position - cell.cast<float>();
  }
}

// As AccumulateRows, each sample the weighted sum of its two sigma nodes' rows.
template <int kWidth>
float InformationGainKernel::AccumulateLearnedRows() {
  using Row = Eigen::Array<float, kWidth, 1>;
  const int block_size = table_.block_size;  // the same for every node (rows of the same width)
  Row sum = Row::Zero();
  for (int m = 0; m < num_samples_; ++m) {
    const float* a = lower_.blocks[m] + static_cast<size_t>(lower_.cell[m]) * block_size;
    const float* b = upper_.blocks[m] + static_cast<size_t>(upper_.cell[m]) * block_size;
    sum += lower_.weight[m] *
               (Eigen::Map<const Row>(a) + lower_.t[m] * Eigen::Map<const Row>(a + kWidth)) +
           upper_.weight[m] *
               (Eigen::Map<const Row>(b) + upper_.t[m] * Eigen::Map<const Row>(b + kWidth));
  }
  Eigen::Map<Row>(accumulator_.data()) = sum;
  return accumulator_[table_.num_levels];  // the row's entropy slot
}

// Each sample m reads P(. | psi_m, sigma_m) as (1 - u) lower + u upper from the two sigma-node
// tables around sigma_m (feedback_model.h), each at its own psi cell.
float InformationGainKernel::AccumulateLearned(const float* reward_p, const float* reward_q) {
  const int levels = table_.num_levels;
  float entropy_sum = 0.0f;
  for (int m = 0; m < num_samples_; ++m) {
    const float psi = std::clamp((reward_p[m] - reward_q[m]) * inverse_scale_[m], -1.0f, 1.0f);
    const FeedbackModel::TablesAround& around = around_[m];
    float* lane = accumulator_.data() + (m % kLanes) * padded_levels_;
    for (const auto& [table, weight] :
         {std::pair{around.lower, 1.0 - around.weight}, std::pair{around.upper, around.weight}}) {
      if (weight == 0.0) continue;
      const float x = (psi + 1.0f) * static_cast<float>(1.0 / table->spacing);
      const int c = std::min(static_cast<int>(x), table->cells - 1);
      const float t = x - static_cast<float>(c);
      const int start = table->band_start[c];
      const int count = table->rows ? levels : std::min(table->width, levels - start);
      const float* value = table->value(c);
      const float* slope = table->slope(c);
      const auto w = static_cast<float>(weight);
      float* out = lane + start;
      for (int j = 0; j < count; ++j) out[j] += w * (value[j] + t * slope[j]);
      entropy_sum += w * static_cast<float>(table->Entropy(c, t));
    }
  }
  return entropy_sum;
}

}  // namespace scalestudy::learner::internal
