// envs/env_pool.h: N environments stepped as one batch by a fixed thread pool.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/thread_pool.h"

namespace vild::envs {

struct EnvPoolOptions {
  int num_envs = 1;
  int num_threads = 1;
  uint64_t seed = 0;  // env i is seeded with seed + i at the first reset()
  EnvOptions env;
};

/// one batch, row-major [num_envs, dim]; buffers are allocated once and reused
struct PoolBatch {
  std::vector<float> obs;        // current observation (after auto-reset where an episode ended)
  std::vector<float> final_obs;  // last observation of the episode that ended (where done)
  std::vector<float> reward;
  std::vector<uint8_t> terminated;
  std::vector<uint8_t> truncated;
  std::vector<uint8_t> unstable;
  std::vector<double> episode_return;  // return of the episode that ended (where done)
  std::vector<int32_t> episode_length;
  bool done(int i) const { return terminated[i] || truncated[i]; }
};

/// Synchronous batched stepping. Finished envs are reset automatically: their row of `obs` holds
/// the new episode's first observation and `final_obs` the finished episode's last one. Results
/// are identical whatever the thread count. An exception in a worker is rethrown by step().
class EnvPool {
 public:
  EnvPool(const std::string& env_id, const EnvPoolOptions& opts);
  ~EnvPool();

  const EnvSpec& spec() const { return spec_; }
  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_threads() const { return pool_.num_threads(); }

  /// resets every env; with reseed (the default), env i is first seeded with seed + i, without
  /// it each env continues its own random stream (gym's reset() without seed())
  const PoolBatch& reset(bool reseed = true);
  /// steps every env with actions [num_envs, act_dim]; with `active` (num_envs flags), envs
  /// whose flag is 0 are not stepped and their rows are left as they were
  const PoolBatch& step(const float* actions, const uint8_t* active = nullptr);

  /// Everything needed to put the pool back exactly where it is: per env, the random stream as it
  /// was before the current episode's reset and the actions taken since. Restoring replays those
  /// actions, so it is exact for every env without serialising physics engines.
  std::string save_state() const;
  /// restores a state from save_state() of a pool with the same env id and size (replays the
  /// current episodes); the batch then holds each env's current observation
  void load_state(const std::string& state);
  const PoolBatch& batch() const { return batch_; }

  Env& env(int i) { return *envs_[static_cast<size_t>(i)]; }
  /// total episodes ended by an unstable simulation
  int64_t unstable_count() const;

 private:
  EnvSpec spec_;
  uint64_t seed_;
  std::vector<std::unique_ptr<Env>> envs_;
  std::vector<double> running_return_;
  // for save_state: per env, the rng before the current episode's reset and the episode's actions
  std::vector<std::string> episode_rng_;
  std::vector<std::vector<float>> episode_actions_;
  PoolBatch batch_;
  ThreadPool pool_;
  int chunk_ = 1;
};

}  // namespace vild::envs
