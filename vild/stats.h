// vild/stats.h: small statistics used by summaries and reports (torch-free).
#pragma once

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

struct RankTestResult {
  double u = 0;        // pairs (x of a, y of b) with x > y, ties counted 1/2
  double p = 0;        // two-sided p-value
  bool exact = false;  // the permutation distribution (else the normal approximation)
};
/// Mann-Whitney U (Wilcoxon rank-sum) test of a against b, two-sided. Values may be +-inf (e.g.
/// "never reached": ranked last, tied with each other); ties get mid-ranks. Exact when the two
/// samples hold at most 60 values together: the p-value of U under every split of the pooled
/// values into groups of a's and b's sizes (conditional on the ties, so exact with them too);
/// else the normal approximation with the tie correction (no continuity correction). NaN fields
/// when a sample is empty or holds a NaN.
RankTestResult mann_whitney_u_test(const std::vector<double>& a, const std::vector<double>& b);

/// the first x[i] at which the mean of y over the `window` values ending at i reaches `level`
/// (window >= 1; non-finite y rows are skipped); +inf when it never does
double first_x_reaching(const std::vector<double>& x, const std::vector<double>& y, double level,
                        std::size_t window);

}  // namespace vild
