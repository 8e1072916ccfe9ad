#include "learner/sigma_prior.h"

#include <cmath>
#include <limits>
#include <string>

namespace scalestudy::learner {

base::Status SigmaPrior::Validate() const {
  if (!(min >= 1e-3 && min <= 100.0))
    return base::Status::Error("sigma prior min must be in [0.001, 100], got " +
                               std::to_string(min));
  if (!(max > min && max <= 100.0))
    return base::Status::Error("sigma prior max must be above min and at most 100, got " +
                               std::to_string(max));
  return base::Status::Ok();
}

double SigmaPrior::LogDensityOfLog(double log_sigma) const {
  return log_sigma >= std::log(min) && log_sigma <= std::log(max)
             ? 0.0
             : -std::numeric_limits<double>::infinity();
}

double SigmaPrior::SampleLog(Rng& rng) const {
  const double lo = std::log(min), hi = std::log(max);
  return lo + (hi - lo) * rng.Uniform();
}

}  // namespace scalestudy::learner
