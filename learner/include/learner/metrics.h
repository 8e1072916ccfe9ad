// Learning-performance measures (paper section 3 and section 6).
#ifndef LEARNER_METRICS_H_
#define LEARNER_METRICS_H_

#include <span>

#include "learner/answer.h"
#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/trajectory_set.h"
#include "learner/types.h"

namespace scalestudy::learner {

// Alignment = w_hat . w_true / (|w_hat| |w_true|), the cosine similarity; 0 if either is 0.
double Alignment(const Vector& w_hat, const Vector& w_true);

// Relative reward as the reference code computes it (not the paper's plain ratio, which is not
// invariant to shifting the features):
//   (w*.phi(rho(w_hat)) - min_k w*.phi_k) / (w*.phi(rho(w*)) - min_k w*.phi_k),
// capped at 1 like the reference; 1 when all trajectories have the same reward under w*.
// 1 means the trajectory optimal for w_hat is optimal for the user; ~0.5 is a random pick.
double RelativeReward(const TrajectorySet& set, const Vector& w_hat, const Vector& w_true);

// Validation answers on one scale: the answers and the model of their slider (e.g. epsilon = 0.1
// for scale queries, epsilon = 1 for soft choice). `model` must outlive the object.
struct ValidationAnswers {
  const FeedbackModel* model = nullptr;
  std::span<const Answer> answers;
};

// Validation log-likelihood (section 6): log P(D_val | D) = log E_{(w, alpha) | D}[P(D_val | w,
// alpha)], the expectation over the posterior samples, computed with log-sum-exp and the exact
// P(mu | psi) of each part's model (at each sample's own sigma when it was learned). Several parts
// make a mixed validation set (appendix, "Validation Set with Mixture Data"): their likelihoods
// multiply inside the expectation. -infinity for a posterior without samples.
double ValidationLogLikelihood(const TrajectorySet& set, const Posterior& posterior,
                               std::span<const ValidationAnswers> validation);
// One scale only.
double ValidationLogLikelihood(const TrajectorySet& set, const FeedbackModel& model,
                               const Posterior& posterior, std::span<const Answer> validation);

}  // namespace scalestudy::learner

#endif  // LEARNER_METRICS_H_
