#include "learner/alpha_prior.h"

#include <limits>

namespace scalestudy::learner {

double UniformAlphaPrior::LogDensity(double alpha) const {
  return alpha > 0.0 && alpha <= 1.0 ? 0.0 : -std::numeric_limits<double>::infinity();
}

double UniformAlphaPrior::Sample(Rng& rng) const { return 1.0 - rng.Uniform(); }  // (0, 1]

}  // namespace scalestudy::learner
