// The probabilistic user model of scale feedback (paper section 3.3, eqs. 5-12).
//
// SIGN CONVENTION (the one place it is defined; every layer follows it):
//   psi > 0 means the user prefers P, the query's FIRST trajectory, shown on the LEFT as "A";
//   psi < 0 prefers Q, the second trajectory, shown on the right as "B"; psi = 0 is indifference.
#ifndef LEARNER_FEEDBACK_MODEL_H_
#define LEARNER_FEEDBACK_MODEL_H_

#include <Eigen/Dense>
#include <memory>
#include <span>
#include <vector>

#include "base/status.h"
#include "learner/probability_table.h"
#include "learner/slider_scale.h"

namespace learner {

// Noiseless scale feedback (eq. 7): psi = clip(reward_gap / (alpha * max_reward_gap), -1, 1),
// where reward_gap = r(P, w) - r(Q, w) and max_reward_gap = delta(w) >= 0.
// Never divides by zero: max_reward_gap = 0 (all rewards equal) gives 0, and alpha * delta
// underflowing gives sign(reward_gap), the limit alpha -> 0.
double Psi(double reward_gap, double alpha, double max_reward_gap);

// P(mu | psi) of eq. 9 and 12: the probability that round(psi + nu, epsilon) = mu with
// nu ~ N(0, sigma^2), i.e. the Gaussian mass of mu's rounding bin with open-ended end bins, so
// that it sums to 1 over the levels. Immutable and cheap to copy (the tables are shared);
// thread-safe.
class FeedbackModel {
 public:
  // sigma in [0.001, 100] (the noise standard deviation in psi units); errors name the field.
  static base::StatusOr<FeedbackModel> Create(const SliderScale& scale, double sigma);

  const SliderScale& scale() const { return scale_; }
  double sigma() const { return sigma_; }
  int num_levels() const { return scale_.num_levels(); }

  // Exact (erfc-based) P(mu_k | psi) and its logarithm; psi in [-1, 1]. LogProbability is
  // accurate far into the tails (it never returns -inf for finite sigma).
  double Probability(int level, double psi) const;
  double LogProbability(int level, double psi) const;

  // Tabulated log-probability for the sampler's hot path: linear interpolation on a uniform
  // psi grid over [-1, 1] of spacing min(5e-4, sigma / 200) (at most 40001 points). The unit
  // tests bound its error against LogProbability.
  double TabulatedLogProbability(int level, double psi) const;
  // sum_k TabulatedLogProbability(levels[k], psi[k]) for psi already in [-1, 1]; the sampler's
  // per-step likelihood. levels.size() == psi.size().
  double SumTabulatedLogProbability(std::span<const int> levels,
                                    const Eigen::Ref<const Eigen::ArrayXd>& psi) const;

  // The banded table of P(mu | psi) and entropies used by information gain.
  const ProbabilityTable& probability_table() const;

 private:
  struct Tables;
  FeedbackModel(SliderScale scale, double sigma, std::shared_ptr<const Tables> tables)
      : scale_(scale), sigma_(sigma), tables_(std::move(tables)) {}

  SliderScale scale_;
  double sigma_;
  std::shared_ptr<const Tables> tables_;
};

}  // namespace learner

#endif  // LEARNER_FEEDBACK_MODEL_H_
