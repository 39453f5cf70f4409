// vild/time_account.h: where a run's wall time went (summary.json's "time", the breakdown that
// `vild train` and `vild bc` print at the end). Torch-free.
//
// Parts are named "env_step", "rl_update", "rl_update.cg", ...: a dotted name is a sub-part of
// the part before its dot (the sub-parts come from the updates' own "time/<x>_ms" metrics), so
// only undotted parts add up to the loop thread's time. The seconds accumulate across resumes
// (the run loop keeps them in its checkpoint).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "vild/metrics.h"

namespace vild {

class TimeAccount {
 public:
  using Parts = std::vector<std::pair<std::string, double>>;  // name, seconds; first-seen order

  void add(const std::string& part, double seconds);
  /// the "time/<x>_ms" entries of an update's metrics as sub-parts "<part>.<x>" (seconds), but
  /// "time/update_ms" (the whole update, which the caller times itself as `part`)
  void add_metric_times(const std::string& part, const Metrics& metrics);

  /// in first-seen order
  const Parts& parts() const { return parts_; }
  /// in the order of a step (pretrain, action_sampling, env_step, storing, buffer_sample,
  /// reward_update, rl_update, update, evaluation, evaluation_wait, checkpoint, logging; others
  /// after them), each part's sub-parts right after it
  Parts ordered() const;
  double seconds(const std::string& part) const;  // 0 if never added
  /// the sum of the undotted parts but `exclude` (time that is not on the loop thread)
  double top_level_sum(const std::vector<std::string>& exclude = {}) const;
  void clear() { parts_.clear(); }
  void set(Parts parts) { parts_ = std::move(parts); }

 private:
  Parts parts_;
};

/// the breakdown as lines for the end of a run: each part's seconds and share of `wall_s`, the
/// sub-parts indented under their part, then what no part accounts for
std::string format_time_breakdown(const TimeAccount::Parts& parts, double wall_s,
                                  const std::vector<std::string>& off_thread);

}  // namespace vild
