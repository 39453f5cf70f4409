// tests/vild/stats_test.cc: report statistics against values computed by hand / with numpy and
// scipy (scipy 1.10: np.std, scipy.special.betainc, scipy.stats.t.sf, scipy.stats.ttest_ind)
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "vild/error.h"
#include "vild/stats.h"

namespace {

const std::vector<double> kA = {4602.6, 4519.2, 4710.0, 4488.1, 4476.3};
const std::vector<double> kB = {1848.0, 2950.5, 1020.2, 1700.9, 1720.4};
const std::vector<double> kC = {4300.0, 4700.0, 4150.0, 4800.0, 4520.0};

TEST(Stats, MeanStdAndStandardError) {
  EXPECT_NEAR(vild::mean({1, 2, 3, 4}), 2.5, 1e-12);
  // population std of {1,2,3,4} = sqrt(1.25); sample std = sqrt(5/3)
  EXPECT_NEAR(vild::stddev({1, 2, 3, 4}, 0), std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(vild::stddev({1, 2, 3, 4}, 1), std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_NEAR(vild::standard_error({1, 2, 3, 4}, 0), std::sqrt(1.25) / 2, 1e-12);
  EXPECT_NEAR(vild::mean(kA), 4559.24, 1e-9);
  EXPECT_NEAR(vild::standard_error(kA, 0), 39.06497766542301, 1e-9);  // np.std(a)/sqrt(5)
  EXPECT_NEAR(vild::standard_error(kA, 1), 43.67597279969844, 1e-9);  // ddof=1
  EXPECT_TRUE(std::isnan(vild::mean({})));
  EXPECT_TRUE(std::isnan(vild::stddev({3.0}, 1)));
  EXPECT_EQ(vild::standard_error({3.0}, 0), 0.0);
  EXPECT_THROW(vild::stddev({1, 2}, -1), vild::Error);
}

TEST(Stats, MeanOfLastWindow) {
  const std::vector<double> v = {10, 20, 30, 40, 50};
  EXPECT_NEAR(vild::mean_of_last(v, 2), 45.0, 1e-12);
  EXPECT_NEAR(vild::mean_of_last(v, 100), 30.0, 1e-12);  // fewer values than the window
  EXPECT_TRUE(std::isnan(vild::mean_of_last({}, 3)));
}

TEST(Stats, IncompleteBetaAndTDistribution) {
  EXPECT_NEAR(vild::incomplete_beta(2.5, 0.5, 0.3), 0.01892712407194565, 1e-12);
  EXPECT_NEAR(vild::incomplete_beta(10, 3, 0.9), 0.889130022255, 1e-10);
  EXPECT_NEAR(vild::incomplete_beta(1, 1, 0.37), 0.37, 1e-12);  // uniform
  EXPECT_EQ(vild::incomplete_beta(2, 3, 0.0), 0.0);
  EXPECT_EQ(vild::incomplete_beta(2, 3, 1.0), 1.0);
  EXPECT_NEAR(vild::t_two_sided_p(2.1, 7), 0.0738711962129226, 1e-12);
  EXPECT_NEAR(vild::t_two_sided_p(-2.1, 7), 0.0738711962129226, 1e-12);
  EXPECT_NEAR(vild::t_two_sided_p(0.5, 3.3), 0.6485350763995585, 1e-12);
  EXPECT_NEAR(vild::t_two_sided_p(0.0, 4), 1.0, 1e-12);
  EXPECT_THROW(vild::incomplete_beta(0, 1, 0.5), vild::Error);
  EXPECT_THROW(vild::t_two_sided_p(1.0, 0), vild::Error);
}

TEST(Stats, StudentAndWelchTTests) {
  // scipy.stats.ttest_ind(a, b): statistic 8.623790184738816, pvalue 2.533715648520894e-05
  auto r = vild::student_t_test(kA, kB);
  EXPECT_NEAR(r.t, 8.623790184738816, 1e-9);
  EXPECT_NEAR(r.dof, 8.0, 1e-12);
  EXPECT_NEAR(r.p, 2.533715648520894e-05, 1e-12);
  // ttest_ind(a, c): 0.5072231482114455, p 0.6256817081139004; Welch (equal_var=False) p 0.6334674061775922
  r = vild::student_t_test(kA, kC);
  EXPECT_NEAR(r.t, 0.5072231482114455, 1e-9);
  EXPECT_NEAR(r.p, 0.6256817081139004, 1e-9);
  const auto w = vild::welch_t_test(kA, kC);
  EXPECT_NEAR(w.t, 0.5072231482114455, 1e-9);  // equal n: same statistic as Student
  EXPECT_NEAR(w.p, 0.6334674061775922, 1e-9);
  EXPECT_LT(w.dof, 8.0);
  // a test against itself: t = 0, p = 1; too few values: NaN; constant samples
  EXPECT_NEAR(vild::student_t_test(kA, kA).p, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(vild::student_t_test({1.0}, kA).p));
  EXPECT_EQ(vild::student_t_test({2, 2, 2}, {2, 2}).p, 1.0);
  EXPECT_EQ(vild::student_t_test({3, 3, 3}, {2, 2}).p, 0.0);
}

TEST(Stats, SpearmanUnchanged) {
  EXPECT_NEAR(vild::spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0, 1e-12);
  EXPECT_NEAR(vild::spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
}


TEST(Stats, MannWhitneyExactMatchesScipyAndBruteForce) {
  // scipy.stats.mannwhitneyu(a, b, method='exact'): U 9, p 0.9047619
  auto r = vild::mann_whitney_u_test({1.5, 2.5, 7, 9}, {3, 4, 5, 6, 8});
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.u, 9.0);
  EXPECT_NEAR(r.p, 0.9047619047619049, 1e-12);
  r = vild::mann_whitney_u_test({0.8, 0.85, 1.36, 2.2, 1.72}, {1.6, 4.06, 2.4, 1.8});  // U 3, p 1/9
  EXPECT_DOUBLE_EQ(r.u, 3.0);
  EXPECT_NEAR(r.p, 1.0 / 9.0, 1e-12);
  // ties and infinities ("never reached"): 39 of the 126 splits as extreme as U = 5 (brute force
  // over itertools.combinations with scipy.stats.rankdata)
  const double inf = std::numeric_limits<double>::infinity();
  r = vild::mann_whitney_u_test({1, 2, 2, inf}, {2, 3, inf, inf, 5});
  EXPECT_DOUBLE_EQ(r.u, 5.0);
  EXPECT_NEAR(r.p, 39.0 / 126.0, 1e-12);
  // the two samples swapped: U' = n m - U, the same two-sided p
  const auto s = vild::mann_whitney_u_test({2, 3, inf, inf, 5}, {1, 2, 2, inf});
  EXPECT_DOUBLE_EQ(s.u, 20.0 - 5.0);
  EXPECT_NEAR(s.p, r.p, 1e-12);
  EXPECT_TRUE(std::isnan(vild::mann_whitney_u_test({}, {1.0}).p));
  EXPECT_TRUE(std::isnan(vild::mann_whitney_u_test({std::nan("")}, {1.0}).p));
}

TEST(Stats, MannWhitneyNormalApproximationMatchesScipy) {
  // 70 values: scipy's method='asymptotic', use_continuity=False gives U 435, p 0.0502078
  std::vector<double> a, b;
  for (int i = 0; i < 40; ++i) a.push_back(i);
  for (int i = 0; i < 30; ++i) b.push_back(i + 10.5);
  const auto r = vild::mann_whitney_u_test(a, b);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.u, 435.0);
  EXPECT_NEAR(r.p, 0.050207753065785406, 1e-9);
}

TEST(Stats, FirstXReachingUsesTheWindowMean) {
  const std::vector<double> x = {0, 10, 20, 30, 40, 50};
  const std::vector<double> y = {0, 5, std::nan(""), 1, 9, 9};
  EXPECT_DOUBLE_EQ(vild::first_x_reaching(x, y, 5.0, 1), 10.0);
  // windows of 2 finite values: (0,5) 2.5, (5,1) 3, (1,9) 5 at x 40
  EXPECT_DOUBLE_EQ(vild::first_x_reaching(x, y, 5.0, 2), 40.0);
  EXPECT_DOUBLE_EQ(vild::first_x_reaching(x, y, 3.0, 2), 30.0);
  EXPECT_TRUE(std::isinf(vild::first_x_reaching(x, y, 9.5, 2)));
  EXPECT_TRUE(std::isinf(vild::first_x_reaching(x, y, 0.0, 7)));  // fewer values than the window
  EXPECT_THROW(vild::first_x_reaching(x, {1.0}, 0.0, 1), std::exception);
}

}  // namespace
