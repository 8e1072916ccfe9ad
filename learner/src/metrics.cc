#include "learner/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace scalestudy::learner {

double Alignment(const Vector& w_hat, const Vector& w_true) {
  const double norms = w_hat.norm() * w_true.norm();
  return norms > 0.0 ? w_hat.dot(w_true) / norms : 0.0;
}

double RelativeReward(const TrajectorySet& set, const Vector& w_hat, const Vector& w_true) {
  const Vector rewards = set.Rewards(w_true);
  const double worst = rewards.minCoeff();
  const double best = rewards.maxCoeff();
  if (!(best > worst)) return 1.0;
  const double achieved = rewards[set.Optimal(w_hat)];
  return std::min(1.0, (achieved - worst) / (best - worst));
}

double ValidationLogLikelihood(const TrajectorySet& set, const Posterior& posterior,
                               std::span<const ValidationAnswers> validation) {
  if (posterior.samples.empty()) return -std::numeric_limits<double>::infinity();
  std::vector<double> log_likelihoods;
  log_likelihoods.reserve(posterior.samples.size());
  for (const PosteriorSample& s : posterior.samples) {
    double sum = 0.0;
    for (const ValidationAnswers& part : validation) {
      for (const Answer& a : part.answers) {
        const double gap = (set.feature(a.p) - set.feature(a.q)).dot(s.w);
        sum += part.model->LogProbability(a.level, Psi(gap, s.alpha, s.delta),
                                          SigmaOf(s, *part.model));
      }
    }
    log_likelihoods.push_back(sum);
  }
  // log (1/M sum_m exp(l_m)) with log-sum-exp.
  const double max_l = *std::max_element(log_likelihoods.begin(), log_likelihoods.end());
  double total = 0.0;
  for (double l : log_likelihoods) total += std::exp(l - max_l);
  return max_l + std::log(total / static_cast<double>(log_likelihoods.size()));
}

double ValidationLogLikelihood(const TrajectorySet& set, const FeedbackModel& model,
                               const Posterior& posterior, std::span<const Answer> validation) {
  const ValidationAnswers part{&model, validation};
  return ValidationLogLikelihood(set, posterior, std::span(&part, 1));
}

}  // namespace scalestudy::learner
