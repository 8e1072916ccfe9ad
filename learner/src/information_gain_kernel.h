// Internal: the vectorised inner loop of information gain (eq. 16).
#ifndef LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_
#define LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_

#include <vector>

#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/probability_table.h"
#include "learner/trajectory_set.h"

namespace scalestudy::learner::internal {

// Precomputes, for one posterior, the rewards of every trajectory under every sample and the
// per-sample scale 1 / (alpha delta), then scores pairs with the model's ProbabilityTable; when
// the model learns sigma, with each sample's own sigma (the two sigma-node tables around it,
// interpolated). Not thread-safe (owns scratch buffers). Reset moves it to another posterior
// in the buffers it has: once they have grown, without allocating.
class InformationGainKernel {
 public:
  InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model);
  InformationGainKernel(const TrajectorySet& set, const FeedbackModel& model,
                        const Posterior& posterior);
  void Reset(const Posterior& posterior);

  // I(mu; (w, alpha)) for the query (p, q) in bits, >= 0.
  double Score(int p, int q);

  // Var_m(psi_m) of the query (p, q) over the samples: cheap (no table), for the upper bound
  // I <= 1/2 log2(1 + Var(psi) / sigma^2) (see query_selection.cc).
  float PsiVariance(int p, int q) const;
  // Upper bounds on PsiVariance(p, q) for every q > p, O(d) per pair, into row_bounds()[q]
  // (entries q <= p are left as they were): the variance of psi before the clipping of eq. 7,
  // which clipping (1-Lipschitz) cannot increase. With x_m = v . z_m, v = phi_p - phi_q and
  // z_m = w_m / (alpha_m delta_m), Var_m(x_m) = v' C v = |y_p - y_q|^2, C the covariance of the
  // z_m and y_i = L' phi_i (L L' = C). Tight when few samples saturate (after a few answers);
  // loose under the prior, where small alphas do. Allows for PsiVariance's single precision
  // (1e-5 relative and absolute) and the factor's error.
  void BoundRow(int p);
  const std::vector<double>& row_bounds() const { return row_bounds_; }
  // E_m[sigma_m^2] and exp(E_m[log sigma_m^2]) over the samples (both sigma^2 when it is fixed),
  // for the same bound with per-sample sigma.
  double mean_sigma2() const { return mean_sigma2_; }
  double geometric_mean_sigma2() const { return geometric_mean_sigma2_; }
  // The tables' error bound for the scores, in bits (see feedback_model.h).
  double score_error() const { return around_.empty() ? 5e-4 : 5e-3; }

 private:
  // bound_points_ and bound_slack_ for the samples of Reset.
  void ResetBound();
  // Fills cell_ and t_ for every sample of the pair (vectorised, branch-free).
  void Locate(const float* reward_p, const float* reward_q);
  // Add P(. | psi_m) of every sample into accumulator_; return sum_m H(P(. | psi_m)).
  // Full rows (start always 0), summed in registers:
  template <int kWidth>
  float AccumulateRows();
  // Bands at varying starts, summed in kLanes memory copies:
  float AccumulateBands();
  // AccumulateRows, AccumulateLearnedRows or AccumulateBands, as the table's width and the model
  // want (one instantiation per width): sum_m H(P(. | psi_m)), the mass in accumulator_.
  float AccumulateLocated(bool learned);
  // H(mean_m P(. | psi_m)) from accumulator_ (eq. 16's first term).
  float MarginalEntropy() const;
  // Learned sigma: two weighted tables per sample. Rows: summed in registers, as above, after
  // LocateLearned; bands: in kLanes copies.
  void LocateLearned(const float* reward_p, const float* reward_q);
  template <int kWidth>
  float AccumulateLearnedRows();
  float AccumulateLearned(const float* reward_p, const float* reward_q);

  const TrajectorySet& set_;
  const FeedbackModel& model_;
  const ProbabilityTable& table_;
  // The centred features (differences are unchanged, and single precision keeps its relative
  // accuracy even when the features carry a large common offset), and per posterior its
  // samples' w (d x M) and the rewards (N x M) in double precision before rounding.
  const Matrix centred_;
  Eigen::MatrixXd weights_, rewards_double_;
  // BoundRow's y_i (N x d; a column per dimension, contiguous over the trajectories) and its
  // +infinity when there is no bound; the row's bounds.
  Eigen::MatrixXd bound_points_;
  double bound_slack_ = 0.0;
  std::vector<double> row_bounds_;
  // The covariance C of the z_m, its Cholesky factor L (of C plus a ridge).
  Eigen::MatrixXd scaled_weights_, covariance_, cholesky_factor_;
  Eigen::VectorXd mean_scaled_weight_;
  Eigen::LLT<Eigen::MatrixXd> cholesky_;
  int num_samples_ = 0;
  float inverse_spacing_;
  std::vector<float> rewards_;        // N x M, row-major
  std::vector<float> inverse_scale_;  // M
  int padded_levels_;                 // floats per accumulator lane
  std::vector<float> accumulator_;    // kLanes x padded_levels_
  std::vector<int> cell_;             // M, scratch
  // M, scratch: a pair's psi (or cell positions), and a sigma side's positions.
  mutable Eigen::ArrayXf pair_buffer_;
  Eigen::ArrayXf side_buffer_;
  std::vector<float> t_;                             // M, scratch
  std::vector<FeedbackModel::TablesAround> around_;  // M when sigma is learned, else empty
  // Learned sigma, per sample: each of the two tables' first block, 1 / spacing and last cell,
  // the weights, and (scratch) the cells and fractions of the pair being scored.
  struct SigmaSide {
    std::vector<const float*> blocks;
    std::vector<float> inverse_spacing, weight, t;
    std::vector<int> last_cell, cell;
  };
  SigmaSide lower_, upper_;
  double mean_sigma2_ = 0.0;
  double geometric_mean_sigma2_ = 0.0;
};

}  // namespace scalestudy::learner::internal

#endif  // LEARNER_SRC_INFORMATION_GAIN_KERNEL_H_
