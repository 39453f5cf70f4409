#include "vild/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "vild/error.h"

namespace vild {

std::vector<double> average_ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> ranks(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double r = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t t = i; t <= j; ++t) ranks[order[t]] = r;
    i = j + 1;
  }
  return ranks;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  VILD_CHECK(a.size() == b.size(), "spearman: lists of different lengths ", a.size(), " and ",
             b.size());
  std::vector<double> x, y;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isfinite(a[i]) && std::isfinite(b[i])) {
      x.push_back(a[i]);
      y.push_back(b[i]);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (x.size() < 2) return nan;
  const auto rx = average_ranks(x), ry = average_ranks(y);
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(rx.begin(), rx.end(), 0.0) / n;
  const double my = std::accumulate(ry.begin(), ry.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < rx.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my);
    sxx += (rx[i] - mx) * (rx[i] - mx);
    syy += (ry[i] - my) * (ry[i] - my);
  }
  if (sxx == 0 || syy == 0) return nan;
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace vild

// ---- summaries over seeds ----
namespace vild {

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v, int ddof) {
  VILD_CHECK(ddof >= 0, "stddev: ddof must be >= 0, got ", ddof);
  if (v.size() <= static_cast<size_t>(ddof)) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - static_cast<size_t>(ddof)));
}

double standard_error(const std::vector<double>& v, int ddof) {
  return stddev(v, ddof) / std::sqrt(static_cast<double>(v.size()));
}

double mean_of_last(const std::vector<double>& v, size_t window) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t n = std::min(window, v.size());
  return std::accumulate(v.end() - static_cast<std::ptrdiff_t>(n), v.end(), 0.0) / static_cast<double>(n);
}

namespace {

// continued fraction of the incomplete beta function (modified Lentz; Numerical Recipes betacf)
double beta_continued_fraction(double a, double b, double x) {
  constexpr int kMaxIter = 300;
  constexpr double kEps = 1e-15, kTiny = 1e-300;
  const double qab = a + b, qap = a + 1, qam = a - 1;
  double c = 1, d = 1 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= kMaxIter; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1) < kEps) break;
  }
  return h;
}

TTestResult t_result(double diff, double se, double dof) {
  TTestResult r;
  r.dof = dof;
  if (se == 0) {
    r.t = diff == 0 ? std::numeric_limits<double>::quiet_NaN()
                    : std::copysign(std::numeric_limits<double>::infinity(), diff);
    r.p = diff == 0 ? 1.0 : 0.0;
    return r;
  }
  r.t = diff / se;
  r.p = t_two_sided_p(r.t, dof);
  return r;
}

TTestResult nan_result() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return TTestResult{nan, nan, nan};
}

}  // namespace

double incomplete_beta(double a, double b, double x) {
  VILD_CHECK(a > 0 && b > 0, "incomplete_beta: a and b must be > 0, got a=", a, " b=", b);
  VILD_CHECK(x >= 0 && x <= 1, "incomplete_beta: x must be in [0, 1], got ", x);
  if (x == 0 || x == 1) return x;
  const double ln_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(ln_front);
  // the continued fraction converges fast for x < (a + 1) / (a + b + 2); use the symmetry otherwise
  if (x < (a + 1) / (a + b + 2)) return front * beta_continued_fraction(a, b, x) / a;
  return 1 - front * beta_continued_fraction(b, a, 1 - x) / b;
}

double t_two_sided_p(double t, double dof) {
  VILD_CHECK(dof > 0, "t_two_sided_p: degrees of freedom must be > 0, got ", dof);
  if (std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0.0;
  // P(|T| > |t|) = I_{dof / (dof + t^2)}(dof / 2, 1 / 2)
  return incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t));
}

TTestResult student_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) return nan_result();
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  const double va = std::pow(stddev(a, 1), 2), vb = std::pow(stddev(b, 1), 2);
  const double dof = na + nb - 2;
  const double pooled = ((na - 1) * va + (nb - 1) * vb) / dof;
  return t_result(mean(a) - mean(b), std::sqrt(pooled * (1 / na + 1 / nb)), dof);
}

TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) return nan_result();
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  const double qa = std::pow(stddev(a, 1), 2) / na, qb = std::pow(stddev(b, 1), 2) / nb;
  const double se2 = qa + qb;
  const double dof = se2 == 0 ? na + nb - 2 : se2 * se2 / (qa * qa / (na - 1) + qb * qb / (nb - 1));
  return t_result(mean(a) - mean(b), std::sqrt(se2), dof);
}

}  // namespace vild

// ---- rank test and curve crossing ----
namespace vild {

RankTestResult mann_whitney_u_test(const std::vector<double>& a, const std::vector<double>& b) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RankTestResult out{nan, nan, false};
  const auto has_nan = [](const std::vector<double>& v) {
    return std::any_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
  };
  if (a.empty() || b.empty() || has_nan(a) || has_nan(b)) return out;
  std::vector<double> pooled(a);
  pooled.insert(pooled.end(), b.begin(), b.end());
  const std::vector<double> ranks = average_ranks(pooled);  // +inf ties with +inf: equal values
  const size_t n = a.size(), m = b.size(), total = n + m;
  double rank_sum = 0;
  for (size_t i = 0; i < n; ++i) rank_sum += ranks[i];
  const double nd = static_cast<double>(n), md = static_cast<double>(m);
  out.u = rank_sum - nd * (nd + 1) / 2;
  const double centre = nd * md / 2, dist = std::fabs(out.u - centre);
  if (total <= 60) {
    // count[j][s]: ways to pick j of the pooled values with doubled rank sum s (mid-ranks are
    // multiples of 1/2, so doubled ones are integers); the counts reach C(60, 30) = 1.2e17,
    // exact in x86's 64-bit-mantissa long double
    std::vector<int> r2(total);
    int max_sum = 0;
    for (size_t i = 0; i < total; ++i) max_sum += r2[i] = static_cast<int>(std::lround(2 * ranks[i]));
    std::vector<std::vector<long double>> count(n + 1, std::vector<long double>(max_sum + 1, 0));
    count[0][0] = 1;
    for (size_t i = 0; i < total; ++i)
      for (size_t j = std::min(n, i + 1); j >= 1; --j)
        for (int s = max_sum; s >= r2[i]; --s) count[j][s] += count[j - 1][s - r2[i]];
    long double all = 0, extreme = 0;
    for (int s = 0; s <= max_sum; ++s) {
      if (count[n][s] == 0) continue;
      const double u = 0.5 * s - nd * (nd + 1) / 2;
      all += count[n][s];
      if (std::fabs(u - centre) >= dist - 1e-9) extreme += count[n][s];
    }
    out.p = static_cast<double>(extreme / all);
    out.exact = true;
    return out;
  }
  // normal approximation: var(U) = n m / 12 ((N + 1) - sum(t^3 - t) / (N (N - 1)))
  std::vector<double> sorted(ranks);
  std::sort(sorted.begin(), sorted.end());
  double ties = 0;
  for (size_t i = 0; i < total;) {
    size_t j = i;
    while (j + 1 < total && sorted[j + 1] == sorted[i]) ++j;
    const double t = static_cast<double>(j - i + 1);
    ties += t * t * t - t;
    i = j + 1;
  }
  const double nn = static_cast<double>(total);
  const double var = nd * md / 12 * ((nn + 1) - ties / (nn * (nn - 1)));
  out.p = var > 0 ? std::erfc(dist / std::sqrt(var) / std::sqrt(2.0)) : 1.0;
  return out;
}

double first_x_reaching(const std::vector<double>& x, const std::vector<double>& y, double level,
                        std::size_t window) {
  VILD_CHECK(x.size() == y.size(), "first_x_reaching: ", x.size(), " x values but ", y.size(),
             " y values; give one x per y");
  VILD_CHECK(window >= 1, "first_x_reaching: window 0; give a window of 1 or more values");
  std::vector<double> seen;  // the finite y values so far
  for (size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    seen.push_back(y[i]);
    if (seen.size() < window) continue;
    double sum = 0;  // summed afresh: no drift from a running sum over long curves
    for (size_t j = seen.size() - window; j < seen.size(); ++j) sum += seen[j];
    if (sum / static_cast<double>(window) >= level) return x[i];
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace vild
