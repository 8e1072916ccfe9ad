// Helpers shared by the learner tests.
#ifndef TESTS_LEARNER_TEST_UTIL_H_
#define TESTS_LEARNER_TEST_UTIL_H_

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/rng.h"
#include "learner/trajectory_set.h"

namespace scalestudy::learner::testing {

// Composite Simpson's rule on [a, b] with `intervals` (even) sub-intervals.
inline double Simpson(const std::function<double(double)>& f, double a, double b,
                      int intervals = 4000) {
  const double h = (b - a) / intervals;
  double sum = f(a) + f(b);
  for (int i = 1; i < intervals; ++i) sum += f(a + i * h) * (i % 2 == 1 ? 4.0 : 2.0);
  return sum * h / 3.0;
}

inline double NormalPdf(double x, double sigma) {
  return std::exp(-0.5 * x * x / (sigma * sigma)) / (sigma * std::sqrt(2.0 * std::numbers::pi));
}

// n x d features uniform in [-1, 1], deterministic for the seed.
inline Matrix RandomFeatures(int n, int d, std::uint64_t seed) {
  Rng rng(seed);
  Matrix m(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) m(i, j) = 2.0 * rng.Uniform() - 1.0;
  return m;
}

inline TrajectorySet MakeSet(const Matrix& features) {
  std::vector<std::string> names, ids;
  for (int j = 0; j < features.cols(); ++j) names.push_back("f" + std::to_string(j));
  for (int i = 0; i < features.rows(); ++i) ids.push_back(std::to_string(i));
  return TrajectorySet::Create(features, names, ids).value();
}

// M samples (w uniform on the sphere, alpha uniform in (0, 1], exact delta(w), log density 0):
// a stand-in posterior for testing the query strategies and metrics.
inline Posterior RandomPosterior(const TrajectorySet& set, int m, std::uint64_t seed) {
  Rng rng(seed);
  Posterior posterior;
  for (int i = 0; i < m; ++i) {
    PosteriorSample s;
    s.w = rng.UnitVector(set.dimension());
    s.alpha = 1.0 - rng.Uniform();
    s.delta = set.MaxRewardGap(s.w);
    posterior.samples.push_back(s);
  }
  return posterior;
}

// Mutual information between the answer mu and the sample index, from its definition:
// I = sum_{m, mu} p(m, mu) log2(p(m, mu) / (p(m) p(mu))), with p(m) = 1/M and the exact model at
// each sample's sigma (its own when learned, else the model's).
inline double BruteForceMutualInformation(const TrajectorySet& set, const FeedbackModel& model,
                                          const Posterior& posterior, int p, int q) {
  const int m_count = static_cast<int>(posterior.samples.size());
  std::vector<std::vector<double>> joint(m_count, std::vector<double>(model.num_levels()));
  std::vector<double> marginal(model.num_levels(), 0.0);
  for (int m = 0; m < m_count; ++m) {
    const PosteriorSample& s = posterior.samples[m];
    const double psi = Psi((set.feature(p) - set.feature(q)).dot(s.w), s.alpha, s.delta);
    for (int k = 0; k < model.num_levels(); ++k) {
      joint[m][k] = model.Probability(k, psi, SigmaOf(s, model)) / m_count;
      marginal[k] += joint[m][k];
    }
  }
  double information = 0.0;
  for (int m = 0; m < m_count; ++m)
    for (int k = 0; k < model.num_levels(); ++k)
      if (joint[m][k] > 0.0)
        information += joint[m][k] * std::log2(joint[m][k] / (marginal[k] / m_count));
  return information;
}

}  // namespace scalestudy::learner::testing

#endif  // TESTS_LEARNER_TEST_UTIL_H_
