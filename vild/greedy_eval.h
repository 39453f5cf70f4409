// vild/greedy_eval.h: greedy test episodes (reference section 2.6): the action scaling to the
// env's bounds, one batch of greedy episodes on an env pool, and a one-off evaluation on fresh envs.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "envs/env.h"
#include "vild/run_loop.h"

namespace vild::envs {
class EnvPool;
}  // namespace vild::envs

namespace vild {

struct DemoData;  // vild/demonstrations.h

/// maps normalised policy actions ([-1, 1] per dim) to the env's bounds: the reference's
/// NormalizeGymWrapper (a * |high| for symmetric bounds), here low + (a + 1)(high - low) / 2
class ActionScaler {
 public:
  explicit ActionScaler(const envs::EnvSpec& spec);
  /// in-place on n rows
  void apply(float* actions, int64_t n) const;

 private:
  std::vector<float> scale_, offset_;
  int dim_;
};

/// how each episode of a batch ended, in env order
struct EpisodeEnds {
  std::vector<int32_t> lengths;    // steps
  std::vector<uint8_t> truncated;  // 1: the time limit, 0: the env's own end (termination)
};

/// what run_greedy_episodes saw, per env, for each step of its episode (row-major): the
/// observation the policy acted on, its normalised action and the env's reward
struct GreedyRecord {
  std::vector<std::vector<float>> obs, act, reward;
};

/// one greedy episode per env of `pool`, stepped as a batch: `act` maps observations [N, obs_dim]
/// to normalised actions [N, act_dim] (float32), `scaler` maps them to the env's bounds; the
/// pool is reset first (reseeded when `reseed`); returns in env order, and into `ends` (when
/// given) each episode's length and whether the time limit ended it, and into `record` (when
/// given) its steps
std::vector<double> run_greedy_episodes(envs::EnvPool& pool,
                                        const std::function<at::Tensor(const at::Tensor&)>& act,
                                        const ActionScaler& scaler, bool reseed,
                                        EpisodeEnds* ends = nullptr,
                                        GreedyRecord* record = nullptr);

/// `episodes` greedy episodes on fresh envs seeded seed + i (as evaluate_greedy), recorded as
/// demonstration data: the observations, the policy's normalised actions, the env's rewards,
/// masks 0 at each episode's last step; episodes in order of env index
DemoData record_greedy_episodes(const std::string& env_id,
                                const std::function<at::Tensor(const at::Tensor&)>& greedy,
                                int episodes, uint64_t seed, int threads);

/// evaluates `episodes` greedy episodes of a policy (normalised actions for [n, obs_dim (+ K)]
/// observations) on fresh envs seeded seed + i; the returns (and the episodes' lengths and
/// time-limit ends, EvalResult::lengths / truncated) are recorded in order of env index.
/// With context_dim K > 0 (InfoGAIL) the policy acts on [s, one-hot(context)], context in [0, K).
EvalResult evaluate_greedy(const std::string& env_id,
                           const std::function<at::Tensor(const at::Tensor&)>& greedy,
                           int episodes, uint64_t seed, int threads, int64_t context = -1,
                           int64_t context_dim = 0);

}  // namespace vild
