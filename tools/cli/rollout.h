// tools/cli/rollout.h: simple policies (random, zero, heuristic) driven over an env pool
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/rng.h"

namespace vild::cli {

struct RolloutOptions {
  std::string env_id;
  std::string policy = "random";
  int episodes = 10;
  uint64_t seed = 0;
  int num_envs = 1;
  int threads = 1;
};

struct ReturnStats {
  double mean = 0, std = 0, min = 0, max = 0, mean_length = 0;
};

struct RolloutResult {
  std::vector<double> returns;
  std::vector<int> lengths;
  int64_t steps = 0;
  double wall_s = 0;
  int64_t unstable = 0;
  ReturnStats stats() const;
};

/// a policy that needs no learning; actions for all envs of a pool at once
class SimplePolicy {
 public:
  virtual ~SimplePolicy() = default;
  virtual void reset_all() {}
  virtual void reset(int /*env*/) {}
  /// obs [n, obs_dim] -> actions [n, act_dim]
  virtual void act(const float* obs, float* actions) = 0;
};

/// "random" (uniform in the bounds, per-env streams from the seed), "zero", or "heuristic" (gym's
/// controllers, for the Box2D envs); throws for unknown names or envs without a heuristic
std::unique_ptr<SimplePolicy> make_simple_policy(const std::string& name, const envs::EnvSpec& spec,
                                                 int num_envs, uint64_t seed);

/// runs the rollout described by the options
RolloutResult run_rollout(const RolloutOptions& options);

}  // namespace vild::cli
