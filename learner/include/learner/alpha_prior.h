// Priors over the saturation parameter alpha in (0, 1] (paper section 3.3).
#ifndef LEARNER_ALPHA_PRIOR_H_
#define LEARNER_ALPHA_PRIOR_H_

#include "learner/rng.h"

namespace scalestudy::learner {

// A prior density over alpha with support within (0, 1]. Implementations are immutable and
// thread-safe.
class AlphaPrior {
 public:
  virtual ~AlphaPrior() = default;
  // log p(alpha) up to a constant; -infinity outside the support.
  virtual double LogDensity(double alpha) const = 0;
  // One draw from the prior.
  virtual double Sample(Rng& rng) const = 0;
};

// alpha ~ Uniform(0, 1], the paper's prior.
class UniformAlphaPrior final : public AlphaPrior {
 public:
  double LogDensity(double alpha) const override;
  double Sample(Rng& rng) const override;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_ALPHA_PRIOR_H_
