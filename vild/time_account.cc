#include "vild/time_account.h"

#include <algorithm>

#include <fmt/format.h>

namespace vild {

void TimeAccount::add(const std::string& part, double seconds) {
  for (auto& [name, s] : parts_) {
    if (name == part) {
      s += seconds;
      return;
    }
  }
  parts_.emplace_back(part, seconds);
}

void TimeAccount::add_metric_times(const std::string& part, const Metrics& metrics) {
  static const std::string kPrefix = "time/", kSuffix = "_ms";
  for (const auto& [key, ms] : metrics) {
    if (key.size() <= kPrefix.size() + kSuffix.size() || key.compare(0, kPrefix.size(), kPrefix) ||
        key.compare(key.size() - kSuffix.size(), kSuffix.size(), kSuffix) ||
        key == "time/update_ms")
      continue;
    const std::string sub = key.substr(kPrefix.size(), key.size() - kPrefix.size() - kSuffix.size());
    add(part + "." + sub, ms * 1e-3);
  }
}

TimeAccount::Parts TimeAccount::ordered() const {
  static const std::vector<std::string> kOrder = {
      "pretrain",      "action_sampling", "env_step",   "storing",
      "buffer_sample", "reward_update",   "rl_update",  "update",
      "evaluation",    "evaluation_wait", "checkpoint", "logging"};
  auto top = [](const std::string& name) { return name.substr(0, name.find('.')); };
  auto rank = [&](const std::string& name) {
    const auto it = std::find(kOrder.begin(), kOrder.end(), top(name));
    if (it != kOrder.end()) return static_cast<size_t>(it - kOrder.begin());
    for (size_t i = 0; i < parts_.size(); ++i)  // unknown parts: first-seen order, after these
      if (top(parts_[i].first) == top(name)) return kOrder.size() + i;
    return kOrder.size() + parts_.size();
  };
  Parts out = parts_;
  std::stable_sort(out.begin(), out.end(), [&](const auto& a, const auto& b) {
    const size_t ra = rank(a.first), rb = rank(b.first);
    if (ra != rb) return ra < rb;
    // the part itself before its sub-parts
    return a.first.find('.') == std::string::npos && b.first.find('.') != std::string::npos;
  });
  return out;
}

double TimeAccount::seconds(const std::string& part) const {
  for (const auto& [name, s] : parts_)
    if (name == part) return s;
  return 0.0;
}

double TimeAccount::top_level_sum(const std::vector<std::string>& exclude) const {
  double sum = 0;
  for (const auto& [name, s] : parts_) {
    if (name.find('.') != std::string::npos) continue;
    if (std::find(exclude.begin(), exclude.end(), name) != exclude.end()) continue;
    sum += s;
  }
  return sum;
}

std::string format_time_breakdown(const TimeAccount::Parts& parts, double wall_s,
                                  const std::vector<std::string>& off_thread) {
  auto share = [&](double s) { return wall_s > 0 ? 100.0 * s / wall_s : 0.0; };
  std::string out = fmt::format("where the {:.1f} s went:\n", wall_s);
  TimeAccount acc;
  acc.set(parts);
  auto is_off = [&](const std::string& name) {
    return std::find(off_thread.begin(), off_thread.end(), name) != off_thread.end();
  };
  for (const auto& [name, s] : parts) {
    if (name.find('.') != std::string::npos) continue;
    out += fmt::format("  {:<28} {:9.1f} s {:5.1f}%{}\n", name, s, share(s),
                       is_off(name) ? "  (on its own thread, overlapping the rest)" : "");
    for (const auto& [sub, ss] : parts)
      if (sub.size() > name.size() + 1 && sub.compare(0, name.size() + 1, name + ".") == 0)
        out += fmt::format("    {:<26} {:9.1f} s {:5.1f}%\n", sub.substr(name.size() + 1), ss,
                           share(ss));
  }
  const double rest = wall_s - acc.top_level_sum(off_thread);
  out += fmt::format("  {:<28} {:9.1f} s {:5.1f}%\n", "other", rest, share(rest));
  return out;
}

}  // namespace vild
