// A simulated user who answers queries by the probabilistic user model (paper eqs. 8-9).
#ifndef LEARNER_SIMULATED_USER_H_
#define LEARNER_SIMULATED_USER_H_

#include "learner/rng.h"
#include "learner/slider_scale.h"
#include "learner/trajectory_set.h"
#include "learner/types.h"

namespace scalestudy::learner {

// Hidden preferences w* (any non-zero scale), saturation alpha* in (0, 1] and noise sigma >= 0.
// Holds a reference to the set, which must outlive the user.
class SimulatedUser {
 public:
  SimulatedUser(const TrajectorySet& set, Vector w_true, double alpha, double sigma);

  const Vector& w_true() const { return w_true_; }
  double alpha() const { return alpha_; }
  double sigma() const { return sigma_; }

  // psi*(P, Q) of the noiseless model (eq. 7); > 0 prefers p (see feedback_model.h).
  double NoiselessPsi(int p, int q) const;
  // round(psi* + nu, epsilon) with nu ~ N(0, sigma^2) (eq. 9), as a level index of `scale`.
  int AnswerLevel(int p, int q, const SliderScale& scale, Rng& rng) const;

 private:
  const TrajectorySet& set_;
  Vector w_true_;
  double alpha_;
  double sigma_;
  double delta_;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_SIMULATED_USER_H_
