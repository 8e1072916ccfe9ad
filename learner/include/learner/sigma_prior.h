// The prior of a learned noise level sigma (the paper's future work, section 7: "interactively
// learning sigma").
#ifndef LEARNER_SIGMA_PRIOR_H_
#define LEARNER_SIGMA_PRIOR_H_

#include "base/status.h"
#include "learner/rng.h"

namespace scalestudy::learner {

// sigma log-uniform on [min, max]: log sigma uniform on [log min, log max]. The sampler moves
// log sigma, so the density below is that of log sigma.
struct SigmaPrior {
  double min = 0.05;
  double max = 1.0;

  // 0.001 <= min < max <= 100; an error naming the bad bound.
  base::Status Validate() const;
  // log p(log sigma) up to a constant: 0 inside [log min, log max], -infinity outside.
  double LogDensityOfLog(double log_sigma) const;
  // One draw of log sigma.
  double SampleLog(Rng& rng) const;

  bool operator==(const SigmaPrior&) const = default;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_SIGMA_PRIOR_H_
