// Internal: the vectorisable inner loop of information gain (eq. 16).
#ifndef LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_
#define LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_

#include <vector>

#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/trajectory_set.h"

namespace learner::internal {

// Precomputes, for one posterior, the rewards of every trajectory under every sample and the
// per-sample scale 1 / (alpha delta), then scores pairs. Not thread-safe (owns a scratch
// buffer); cheap to build per selection.
class InformationGainKernel {
 public:
  InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model,
                        const Posterior& posterior);

  // I(mu; (w, alpha)) for the query (p, q) in bits, >= 0.
  double Score(int p, int q);

 private:
  template <int kStride>
  double ScoreFixed(const float* reward_p, const float* reward_q);
  double ScoreGeneric(const float* reward_p, const float* reward_q);
  double Finish(double entropy_sum);

  int num_samples_;
  int levels_;
  int stride_;
  int table_size_;
  float inverse_spacing_;
  const float* probability_;
  const float* entropy_;
  std::vector<float> rewards_;  // N x M, row-major
  std::vector<float> inverse_scale_;  // M
  std::vector<float> accumulator_;    // stride
};

}  // namespace learner::internal

#endif  // LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_
