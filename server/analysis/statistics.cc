#include "analysis/statistics.h"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <vector>

namespace scalestudy::analysis {

MeanAndError Summarize(std::span<const double> values) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  MeanAndError out{static_cast<int>(values.size()), kNaN, kNaN};
  if (values.empty()) return out;
  double sum = 0.0;
  for (double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  if (values.size() < 2) return out;
  double squares = 0.0;
  for (double v : values) squares += (v - out.mean) * (v - out.mean);
  const double n = static_cast<double>(values.size());
  out.standard_error = std::sqrt(squares / (n - 1.0)) / std::sqrt(n);
  return out;
}

std::optional<PairedTTestResult> PairedTTest(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.size() < 2) return std::nullopt;
  std::vector<double> differences(a.size());
  for (size_t i = 0; i < a.size(); ++i) differences[i] = a[i] - b[i];
  const MeanAndError d = Summarize(differences);
  PairedTTestResult out;
  out.n = d.n;
  out.mean_difference = d.mean;
  out.degrees_of_freedom = d.n - 1;
  if (!(d.standard_error > 0.0)) {  // every difference equal
    out.t = d.mean == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), d.mean);
    out.p_value = d.mean == 0.0 ? 1.0 : 0.0;
    return out;
  }
  out.t = d.mean / d.standard_error;
  const boost::math::students_t distribution(out.degrees_of_freedom);
  // The upper tail directly (cdf of the complement), not 1 - cdf: exact for tiny p.
  out.p_value = 2.0 * boost::math::cdf(boost::math::complement(distribution, std::fabs(out.t)));
  return out;
}

}  // namespace scalestudy::analysis
