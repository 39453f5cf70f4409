// algorithms/rl/gae.h: generalised advantage estimation (spec §3.1), shared by TRPO and PPO.
#pragma once

#include <ATen/core/Tensor.h>

namespace vild::algo {

struct GaeOptions {
  double gamma = 0.99;
  double lambda = 0.97;  // the reference's gae_tau
  /// false (reference): a truncated row (time limit) ends the episode like a terminal one, so its
  /// value target is the reward alone. true (corrected): truncated rows bootstrap from
  /// V(next_obs), and so does a last row that is not an episode end.
  bool bootstrap = false;
  /// normalise the advantages to zero mean, unit (unbiased) std + 1e-8 (the reference does)
  bool normalize = true;
};

struct GaeResult {
  at::Tensor advantages;  // [N], normalised when options.normalize
  at::Tensor returns;     // [N] value targets A + V, from the un-normalised advantages
};

/// GAE over a batch in time order (episodes back to back). All inputs are [N] float32:
/// rewards, values V(obs), terminated and truncated flags (0/1). next_values = V(next_obs) is
/// read only when options.bootstrap and may be undefined otherwise. The backward recursion is
///   cont_i = !(terminated_i || truncated_i) && i < N-1
///   v'_i   = cont_i ? V_{i+1} : (bootstrap && !terminated_i ? V(next_obs_i) : 0)
///   delta_i = r_i + gamma v'_i - V_i,  A_i = delta_i + gamma lambda cont_i A_{i+1}
/// which with bootstrap = false is exactly the reference's masked recursion.
GaeResult compute_gae(const at::Tensor& rewards, const at::Tensor& values,
                      const at::Tensor& next_values, const at::Tensor& terminated,
                      const at::Tensor& truncated, const GaeOptions& options);

/// (x - mean) / (std + 1e-8) with the unbiased std (spec §3.1)
at::Tensor normalize_advantages(const at::Tensor& advantages);

}  // namespace vild::algo
