#include "environments/cross_entropy_optimizer.h"

#include <algorithm>
#include <numeric>
#include <vector>

namespace scalestudy::environments {

OptimizationResult MaximizeCrossEntropy(const std::function<double(const learner::Vector&)>& f,
                                        int dimension, double lower, double upper,
                                        const CrossEntropyOptions& options, learner::Rng& rng) {
  learner::Vector mean = learner::Vector::Constant(dimension, 0.5 * (lower + upper));
  learner::Vector std =
      learner::Vector::Constant(dimension, options.initial_std * (upper - lower) / 2);
  OptimizationResult best{mean, f(mean)};
  std::vector<learner::Vector> samples(options.population, learner::Vector(dimension));
  std::vector<double> values(options.population);
  std::vector<int> order(options.population);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    for (int s = 0; s < options.population; ++s) {
      for (int i = 0; i < dimension; ++i) {
        samples[s][i] = std::clamp(mean[i] + std[i] * rng.Normal(), lower, upper);
      }
      values[s] = f(samples[s]);
      if (values[s] > best.value) best = {samples[s], values[s]};
    }
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(
        order.begin(), order.begin() + options.elites, order.end(),
        [&](int a, int b) { return values[a] > values[b] || (values[a] == values[b] && a < b); });
    learner::Vector elite_mean = learner::Vector::Zero(dimension);
    for (int e = 0; e < options.elites; ++e) elite_mean += samples[order[e]];
    elite_mean /= options.elites;
    learner::Vector elite_var = learner::Vector::Zero(dimension);
    for (int e = 0; e < options.elites; ++e) {
      elite_var += (samples[order[e]] - elite_mean).cwiseAbs2();
    }
    elite_var /= options.elites;
    mean = options.smoothing * elite_mean + (1 - options.smoothing) * mean;
    std = options.smoothing * elite_var.cwiseSqrt() + (1 - options.smoothing) * std;
  }
  return best;
}

}  // namespace scalestudy::environments
