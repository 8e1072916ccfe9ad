// A small, seedable, platform-independent random number generator.
//
// Every random draw in the learner goes through an injected Rng, so a seed fixes a result on
// every platform and standard library (std:: distributions are implementation-defined).
#ifndef LEARNER_RNG_H_
#define LEARNER_RNG_H_

#include <cstdint>
#include <initializer_list>

#include "learner/types.h"

namespace scalestudy::learner {

// xoshiro256** seeded through splitmix64. Not thread-safe: one Rng per thread or per task.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t NextU64();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform();
  // Uniform integer in [0, n); n > 0. Unbiased (rejection sampling).
  int UniformInt(int n);
  // Standard normal N(0, 1) (Marsaglia polar method).
  double Normal();
  // A d-vector uniform on the unit sphere S^{d-1}.
  Vector UnitVector(int d);

 private:
  std::uint64_t s_[4];
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

// Derives an independent seed from a base seed and a path of indices (e.g. user, run, iteration),
// so that parallel work can be seeded without depending on scheduling order.
std::uint64_t DeriveSeed(std::uint64_t base, std::initializer_list<std::uint64_t> path);

}  // namespace scalestudy::learner

#endif  // LEARNER_RNG_H_
