#include "tools/experiment/learning_speed.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "vild/stats.h"

namespace vild::experiment {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// the mean of the first `window` finite values (all of them when fewer); NaN when none
double mean_of_first(const std::vector<double>& v, std::size_t window) {
  std::vector<double> first;
  for (double x : v) {
    if (first.size() == window) break;
    if (std::isfinite(x)) first.push_back(x);
  }
  return mean(first);
}
}  // namespace

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  if (n % 2 == 1) return v[n / 2];
  const double lo = v[n / 2 - 1], hi = v[n / 2];
  return std::isinf(hi) ? hi : 0.5 * (lo + hi);
}

LearningSpeed learning_speed(const std::vector<Curve>& ours, const std::vector<Curve>& theirs,
                             double their_final_mean, std::size_t window) {
  LearningSpeed s;
  s.start = s.level = s.ours_median = s.theirs_median = s.p = kNaN;
  if (theirs.empty() || !std::isfinite(their_final_mean)) return s;
  std::vector<double> starts;
  for (const auto& c : theirs) starts.push_back(mean_of_first(c.second, window));
  s.start = mean(starts);
  if (!(their_final_mean > s.start)) return s;
  s.level = s.start + 0.5 * (their_final_mean - s.start);
  for (const auto& c : ours) s.ours.push_back(first_x_reaching(c.first, c.second, s.level, window));
  for (const auto& c : theirs)
    s.theirs.push_back(first_x_reaching(c.first, c.second, s.level, window));
  s.ours_median = median_of(s.ours);
  s.theirs_median = median_of(s.theirs);
  const RankTestResult t = mann_whitney_u_test(s.ours, s.theirs);
  s.p = t.p;
  s.exact = t.exact;
  return s;
}

std::string steps_text(double steps) {
  if (std::isnan(steps)) return "–";
  if (std::isinf(steps)) return "never";
  if (steps >= 1e6) return fmt::format("{:.2f}M", steps / 1e6);
  if (steps >= 1e3) return fmt::format("{:.0f}k", steps / 1e3);
  return fmt::format("{:.0f}", steps);
}

}  // namespace vild::experiment
