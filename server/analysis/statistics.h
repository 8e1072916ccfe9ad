// Descriptive statistics and the paired-sample t-test the paper reports (section 6, "paired-sample
// t-test"), for `scalestudy analyze` and the dashboard.
#ifndef SERVER_ANALYSIS_STATISTICS_H_
#define SERVER_ANALYSIS_STATISTICS_H_

#include <optional>
#include <span>

namespace scalestudy::analysis {

// Mean and standard error of the mean, s / sqrt(n) with the sample standard deviation s
// (divisor n - 1). The error is NaN for n < 2; both are NaN for n = 0.
struct MeanAndError {
  int n = 0;
  double mean = 0.0;
  double standard_error = 0.0;
};
MeanAndError Summarize(std::span<const double> values);

// Paired-sample t-test of a against b (same length, pairs at equal indices): the differences
// d_i = a_i - b_i, t = mean(d) / (s_d / sqrt(n)) with n - 1 degrees of freedom, and the
// two-sided p = 2 (1 - F_{n-1}(|t|)), F the Student t distribution (Boost.Math).
// When every difference is equal, t is +-infinity (p = 0), or 0 with p = 1 if they are all 0.
struct PairedTTestResult {
  int n = 0;
  double mean_difference = 0.0;
  double t = 0.0;
  int degrees_of_freedom = 0;
  double p_value = 1.0;
};
// nullopt when the lengths differ or there are fewer than 2 pairs.
std::optional<PairedTTestResult> PairedTTest(std::span<const double> a, std::span<const double> b);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_STATISTICS_H_
