// The answer levels of a slider with step epsilon (paper section 3.3).
#ifndef LEARNER_SLIDER_SCALE_H_
#define LEARNER_SLIDER_SCALE_H_

#include <string>

#include "base/status.h"

namespace scalestudy::learner {

// Levels mu_k = -1 + k * epsilon, k = 0 .. L-1, L = 2 / epsilon + 1, spanning [-1, 1]:
// epsilon = 0.1 gives the 21-level scale, epsilon = 1 soft choice {-1, 0, 1}, epsilon = 2 strict
// choice {-1, 1}. 2 / epsilon must be an integer so that both ends are levels.
// Answers are stored as the level index k (an integer: no floating-point drift).
class SliderScale {
 public:
  // epsilon in (0, 2] with 2 / epsilon an integer (to 1e-9); otherwise an error naming epsilon.
  static base::StatusOr<SliderScale> Create(double epsilon);
  static SliderScale Scale(double epsilon) { return Create(epsilon).value(); }  // aborts if invalid

  double epsilon() const { return epsilon_; }
  int num_levels() const { return num_levels_; }
  // mu_k; k in [0, num_levels()).
  double Level(int k) const;
  // round(x, epsilon): the index of the level whose rounding bin holds x, i.e. the closest level
  // (a tie goes up, bins being half-open); x outside [-1, 1] maps to an end level (eq. 9).
  int NearestLevel(double x) const;
  // Index of the level equal to `value` (within 1e-6), or -1 when `value` is not on the grid.
  int LevelIndexOf(double value) const;
  // Rounding bin of level k: [lower, upper), with lower = -inf for k = 0, upper = +inf for the
  // last level. Interior bins are [mu_k - epsilon / 2, mu_k + epsilon / 2).
  double BinLower(int k) const;
  double BinUpper(int k) const;

 private:
  SliderScale(double epsilon, int num_levels) : epsilon_(epsilon), num_levels_(num_levels) {}
  double epsilon_;
  int num_levels_;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_SLIDER_SCALE_H_
