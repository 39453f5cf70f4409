// vild/stats.h: small statistics used by summaries and reports (torch-free).
#pragma once

#include <cstddef>
#include <cstddef>
#include <vector>

namespace vild {

/// Spearman rank correlation of two equally long lists (average ranks for ties), over the pairs
/// where both values are finite; NaN when fewer than 2 such pairs or a list is constant there
double spearman(const std::vector<double>& a, const std::vector<double>& b);

/// average ranks (1-based; ties get the mean of their ranks)
std::vector<double> average_ranks(const std::vector<double>& v);

// ---- summaries over seeds (experiment reports, reference_spec 2.6) ----
/// arithmetic mean; NaN for an empty list
double mean(const std::vector<double>& v);
/// standard deviation with `ddof` delta degrees of freedom (0: population, numpy's default;
/// 1: sample); NaN when v.size() <= ddof
double stddev(const std::vector<double>& v, int ddof);
/// standard error of the mean = stddev(v, ddof) / sqrt(n); NaN when v.size() <= ddof.
/// Experiment reports use ddof 0 (np.std(x) / sqrt(n), the reference's convention for its
/// evaluation s.e., reference_spec 2.6)
double standard_error(const std::vector<double>& v, int ddof = 0);
/// mean of the last `window` values (all of them when fewer); NaN for an empty list
double mean_of_last(const std::vector<double>& v, std::size_t window);

/// regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1]
double incomplete_beta(double a, double b, double x);
/// two-sided p-value of a Student t statistic with `dof` degrees of freedom (dof > 0, may be
/// fractional); NaN for a NaN statistic
double t_two_sided_p(double t, double dof);

struct TTestResult {
  double t = 0;      // (mean(a) - mean(b)) / standard error of the difference
  double dof = 0;    // degrees of freedom
  double p = 0;      // two-sided p-value
};
/// two-sample t-test with pooled variance (Student; scipy.stats.ttest_ind's default). Needs
/// at least 2 values per sample; NaN fields otherwise. Identical constant samples give t = NaN
/// and p = 1 when the means are equal, t = +-inf and p = 0 otherwise.
TTestResult student_t_test(const std::vector<double>& a, const std::vector<double>& b);
/// Welch's two-sample t-test (unequal variances; Welch-Satterthwaite degrees of freedom)
TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace vild
