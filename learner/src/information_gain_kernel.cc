#include "information_gain_kernel.h"

#include <algorithm>
#include <cmath>

namespace learner::internal {

InformationGainKernel::InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model,
                                             const Posterior& posterior)
    : num_samples_(static_cast<int>(posterior.samples.size())),
      levels_(model.num_levels()),
      stride_(model.TableStride()),
      table_size_(model.TableSize()),
      inverse_spacing_(static_cast<float>(1.0 / model.TableSpacing())),
      probability_(model.ProbabilityTable()),
      entropy_(model.EntropyTable()) {
  const int n = set.size();
  const int d = set.dimension();
  Eigen::MatrixXd weights(d, num_samples_);
  inverse_scale_.resize(num_samples_);
  for (int m = 0; m < num_samples_; ++m) {
    const PosteriorSample& s = posterior.samples[m];
    weights.col(m) = s.w;
    // psi = gap / (alpha delta) (eq. 7); a zero delta means every gap is 0, so psi = 0.
    const double scale = s.alpha * s.delta;
    inverse_scale_[m] = scale > 0.0 ? static_cast<float>(std::min(1.0 / scale, 1e30)) : 0.0f;
  }
  const Eigen::MatrixXd rewards = set.features() * weights;  // N x M
  rewards_.resize(static_cast<size_t>(n) * num_samples_);
  for (int i = 0; i < n; ++i) {
    for (int m = 0; m < num_samples_; ++m) {
      rewards_[static_cast<size_t>(i) * num_samples_ + m] = static_cast<float>(rewards(i, m));
    }
  }
  accumulator_.resize(stride_);
}

double InformationGainKernel::Score(int p, int q) {
  const float* reward_p = rewards_.data() + static_cast<size_t>(p) * num_samples_;
  const float* reward_q = rewards_.data() + static_cast<size_t>(q) * num_samples_;
  switch (stride_) {
    case 8:
      return ScoreFixed<8>(reward_p, reward_q);
    case 16:
      return ScoreFixed<16>(reward_p, reward_q);
    case 24:
      return ScoreFixed<24>(reward_p, reward_q);
    case 32:
      return ScoreFixed<32>(reward_p, reward_q);
    default:
      return ScoreGeneric(reward_p, reward_q);
  }
}

// Sums P(. | psi_m) into accumulator_ (interpolated table rows) and returns sum_m H(psi_m).
template <int kStride>
double InformationGainKernel::ScoreFixed(const float* reward_p, const float* reward_q) {
  alignas(32) float accumulator[kStride] = {};
  float entropy_sum = 0.0f;
  const int last_cell = table_size_ - 2;
  for (int m = 0; m < num_samples_; ++m) {
    const float psi = std::clamp((reward_p[m] - reward_q[m]) * inverse_scale_[m], -1.0f, 1.0f);
    const float position = (psi + 1.0f) * inverse_spacing_;
    const int cell = std::min(static_cast<int>(position), last_cell);
    const float t = position - static_cast<float>(cell);
    const float* row0 = probability_ + static_cast<size_t>(cell) * kStride;
    const float* row1 = row0 + kStride;
    for (int l = 0; l < kStride; ++l) accumulator[l] += row0[l] + t * (row1[l] - row0[l]);
    entropy_sum += entropy_[cell] + t * (entropy_[cell + 1] - entropy_[cell]);
  }
  std::copy(accumulator, accumulator + kStride, accumulator_.begin());
  return Finish(entropy_sum);
}

double InformationGainKernel::ScoreGeneric(const float* reward_p, const float* reward_q) {
  std::fill(accumulator_.begin(), accumulator_.end(), 0.0f);
  float entropy_sum = 0.0f;
  const int last_cell = table_size_ - 2;
  for (int m = 0; m < num_samples_; ++m) {
    const float psi = std::clamp((reward_p[m] - reward_q[m]) * inverse_scale_[m], -1.0f, 1.0f);
    const float position = (psi + 1.0f) * inverse_spacing_;
    const int cell = std::min(static_cast<int>(position), last_cell);
    const float t = position - static_cast<float>(cell);
    const float* row0 = probability_ + static_cast<size_t>(cell) * stride_;
    const float* row1 = row0 + stride_;
    for (int l = 0; l < stride_; ++l) accumulator_[l] += row0[l] + t * (row1[l] - row0[l]);
    entropy_sum += entropy_[cell] + t * (entropy_[cell + 1] - entropy_[cell]);
  }
  return Finish(entropy_sum);
}

// Eq. 16 rearranged: I = H(mean_m P(. | psi_m)) - mean_m H(P(. | psi_m)).
double InformationGainKernel::Finish(double entropy_sum) {
  const double inverse_m = 1.0 / num_samples_;
  double marginal_entropy = 0.0;
  for (int l = 0; l < levels_; ++l) {
    const double q = accumulator_[l] * inverse_m;
    if (q > 0.0) marginal_entropy -= q * std::log2(q);
  }
  return std::max(0.0, marginal_entropy - entropy_sum * inverse_m);
}

}  // namespace learner::internal
