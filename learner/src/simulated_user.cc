#include "learner/simulated_user.h"

#include "learner/feedback_model.h"

namespace scalestudy::learner {

SimulatedUser::SimulatedUser(const TrajectorySet& set, Vector w_true, double alpha, double sigma)
    : set_(set),
      w_true_(std::move(w_true)),
      alpha_(alpha),
      sigma_(sigma),
      delta_(set.MaxRewardGap(w_true_)) {}

double SimulatedUser::NoiselessPsi(int p, int q) const {
  const double gap = (set_.feature(p) - set_.feature(q)).dot(w_true_);
  return Psi(gap, alpha_, delta_);
}

int SimulatedUser::AnswerLevel(int p, int q, const SliderScale& scale, Rng& rng) const {
  const double noise = sigma_ > 0.0 ? sigma_ * rng.Normal() : 0.0;
  return scale.NearestLevel(NoiselessPsi(p, q) + noise);
}

}  // namespace scalestudy::learner
