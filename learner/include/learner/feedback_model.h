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
#include "learner/sigma_prior.h"
#include "learner/slider_scale.h"

namespace scalestudy::learner {

// Noiseless scale feedback (eq. 7): psi = clip(reward_gap / (alpha * max_reward_gap), -1, 1),
// where reward_gap = r(P, w) - r(Q, w) and max_reward_gap = delta(w) >= 0.
// Never divides by zero: max_reward_gap = 0 (all rewards equal) gives 0, and alpha * delta
// underflowing gives sign(reward_gap), the limit alpha -> 0.
double Psi(double reward_gap, double alpha, double max_reward_gap);

// P(mu | psi) of eq. 9 and 12: the probability that round(psi + nu, epsilon) = mu with
// nu ~ N(0, sigma^2), i.e. the Gaussian mass of mu's rounding bin with open-ended end bins, so
// that it sums to 1 over the levels. Immutable and cheap to copy (the tables are shared);
// thread-safe.
//
// sigma is either fixed (Create) or learned (CreateLearned): then it is a parameter of the
// posterior with a log-uniform prior, and the model also tabulates P(mu | psi, sigma) for every
// sigma of the prior's range on a grid of "sigma nodes" uniform in log sigma, interpolated
// linearly in log sigma (the sampler's and information gain's per-sample sigma).
class FeedbackModel {
 public:
  // sigma in [0.001, 100] (the noise standard deviation in psi units); errors name the field.
  static base::StatusOr<FeedbackModel> Create(const SliderScale& scale, double sigma);
  // sigma learned, with prior `prior` (validated). Builds about 10 MB of tables at epsilon = 0.1
  // and prior [0.05, 1] in ~0.2 s: create once per study, copies share them.
  static base::StatusOr<FeedbackModel> CreateLearned(const SliderScale& scale, SigmaPrior prior);

  const SliderScale& scale() const { return scale_; }
  // The fixed sigma; for a learned model the geometric centre of its prior (where the two-
  // argument functions below evaluate).
  double sigma() const { return sigma_; }
  int num_levels() const { return scale_.num_levels(); }
  bool learns_sigma() const { return learns_sigma_; }
  // The prior of a learned sigma (meaningful only when learns_sigma()).
  const SigmaPrior& sigma_prior() const { return sigma_prior_; }

  // Exact (erfc-based) P(mu_k | psi) and its logarithm; psi in [-1, 1]. LogProbability is
  // accurate far into the tails (it never returns -inf for finite sigma).
  double Probability(int level, double psi) const;
  double LogProbability(int level, double psi) const;
  // The same at any noise level sigma > 0 (the scale's bins, this sigma).
  double Probability(int level, double psi, double sigma) const;
  double LogProbability(int level, double psi, double sigma) const;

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

  // Learned sigma only (learns_sigma()); sigma is clamped to the prior's range.
  // Tabulated log P(mu | psi, sigma): on each sigma node a psi grid of spacing sigma_node / 40
  // (error <= 1 / (8 * 40^2): the bin mass is log-concave in psi with curvature <= 1 / sigma^2),
  // linear in log sigma between nodes 0.025 apart (error ~ 0.025^2 / 4 * z^2 for an answer
  // z = distance / sigma from its bin). The unit tests bound the total against LogProbability:
  // <= 3e-3 where log P >= -10, <= 5e-4 |log P| beyond.
  double TabulatedLogProbability(int level, double psi, double sigma) const;
  double SumTabulatedLogProbability(std::span<const int> levels,
                                    const Eigen::Ref<const Eigen::ArrayXd>& psi,
                                    double sigma) const;
  // The information-gain tables of the two sigma nodes around sigma (0.05 apart in log sigma)
  // and the weight of the upper one: P(. | psi, sigma) ~ (1 - weight) lower(psi) + weight
  // upper(psi), the entropy likewise; tested to within 1e-3 in P and 2e-3 bits in entropy.
  struct TablesAround {
    const ProbabilityTable* lower;
    const ProbabilityTable* upper;
    double weight;
  };
  TablesAround ProbabilityTablesAround(double sigma) const;

 private:
  struct Tables;
  FeedbackModel(SliderScale scale, double sigma, std::shared_ptr<const Tables> tables)
      : scale_(scale), sigma_(sigma), tables_(std::move(tables)) {}

  SliderScale scale_;
  double sigma_;
  bool learns_sigma_ = false;
  SigmaPrior sigma_prior_;
  std::shared_ptr<const Tables> tables_;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_FEEDBACK_MODEL_H_
