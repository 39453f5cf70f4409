// vild/demo_scoring.h: how a learned reward scores each demonstrator of a data set.
//
// Demonstrations of mixed quality are the whole premise: a reward learned from them is useful
// when it ranks the good demonstrators above the bad ones. VILD's covariance estimates say how it
// weighs each demonstrator, but GAIL, UID, RIL-Co and the other discriminators have no such
// estimate. This scores every demonstrator's rows with a run's reward (`vild reward`): the mean
// and spread per demonstrator, and the rank correlation of those means with the demonstrators'
// true returns (the rewards stored in the files).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vild/demo_summary.h"

namespace vild {

class Demonstrations;
class RewardFunction;

/// one demonstrator k under a learned reward
struct DemonstratorScore {
  DemoInfo info;           // the demonstrator as `vild data info` describes it (mean_return, ...)
  double reward_mean = 0;  // the learned reward over the demonstrator's rows
  double reward_sd = 0;    // population standard deviation over the rows
};

struct DemoScoring {
  std::vector<DemonstratorScore> demonstrators;  // in demonstrator order k = 0 .. K-1
  /// Spearman rank correlation of reward_mean with mean_return over the demonstrators
  /// (NaN with fewer than two, or when either list is constant)
  double spearman_return = 0;
  /// the same against the noise levels, sign flipped (more noise, worse): NaN where unknown
  double spearman_noise = 0;
};

/// scores every row of `demos` with `reward` (its obs/act/next_obs; terminated 0, truncated 1 at
/// episode ends) in chunks of `chunk_rows`, without gradient
DemoScoring score_demonstrators(RewardFunction& reward, const Demonstrations& demos,
                                int64_t chunk_rows = 4096);

}  // namespace vild
