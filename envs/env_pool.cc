#include "envs/env_pool.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "envs/registry.h"

namespace vild::envs {

EnvPool::EnvPool(const std::string& env_id, const EnvPoolOptions& opts)
    : seed_(opts.seed), pool_(std::max(1, std::min(opts.num_threads, std::max(1, opts.num_envs)))) {
  if (opts.num_envs < 1)
    throw std::invalid_argument("EnvPool: num_envs must be >= 1, got " +
                                std::to_string(opts.num_envs) + " (set --num-envs)");
  if (opts.num_threads < 1)
    throw std::invalid_argument("EnvPool: num_threads must be >= 1, got " +
                                std::to_string(opts.num_threads) + " (set --threads)");
  envs_.resize(static_cast<size_t>(opts.num_envs));
  // build the envs in parallel (MuJoCo model compilation dominates construction)
  pool_.run(opts.num_envs, [&](int i) { envs_[static_cast<size_t>(i)] = make_env(env_id, opts.env); });
  spec_ = envs_[0]->spec();
  const size_t n = envs_.size(), od = static_cast<size_t>(spec_.obs_dim);
  batch_.obs.assign(n * od, 0.f);
  batch_.final_obs.assign(n * od, 0.f);
  batch_.reward.assign(n, 0.f);
  batch_.terminated.assign(n, 0);
  batch_.truncated.assign(n, 0);
  batch_.unstable.assign(n, 0);
  batch_.episode_return.assign(n, 0.0);
  batch_.episode_length.assign(n, 0);
  running_return_.assign(n, 0.0);
  // tasks are contiguous chunks of envs: a few per thread balances load without much overhead
  const int tasks = std::min(opts.num_envs, pool_.num_threads() * 4);
  chunk_ = (opts.num_envs + tasks - 1) / tasks;
}

EnvPool::~EnvPool() = default;

const PoolBatch& EnvPool::reset() {
  const int n = num_envs(), od = spec_.obs_dim;
  const int tasks = (n + chunk_ - 1) / chunk_;
  pool_.run(tasks, [&](int t) {
    for (int i = t * chunk_; i < std::min(n, (t + 1) * chunk_); ++i) {
      envs_[i]->reset(batch_.obs.data() + static_cast<size_t>(i) * od, seed_ + static_cast<uint64_t>(i));
      batch_.reward[i] = 0.f;
      batch_.terminated[i] = batch_.truncated[i] = batch_.unstable[i] = 0;
      running_return_[i] = 0.0;
    }
  });
  return batch_;
}

const PoolBatch& EnvPool::step(const float* actions) {
  const int n = num_envs(), od = spec_.obs_dim, ad = spec_.act_dim;
  const int tasks = (n + chunk_ - 1) / chunk_;
  pool_.run(tasks, [&](int t) {
    for (int i = t * chunk_; i < std::min(n, (t + 1) * chunk_); ++i) {
      float* obs = batch_.obs.data() + static_cast<size_t>(i) * od;
      Env& env = *envs_[i];
      const StepResult r = env.step(actions + static_cast<size_t>(i) * ad, obs);
      batch_.reward[i] = static_cast<float>(r.reward);
      batch_.terminated[i] = r.terminated;
      batch_.truncated[i] = r.truncated;
      batch_.unstable[i] = r.unstable;
      running_return_[i] += r.reward;
      if (r.terminated || r.truncated) {
        std::memcpy(batch_.final_obs.data() + static_cast<size_t>(i) * od, obs,
                    sizeof(float) * static_cast<size_t>(od));
        batch_.episode_return[i] = running_return_[i];
        batch_.episode_length[i] = env.elapsed_steps();
        running_return_[i] = 0.0;
        env.reset(obs);
      }
    }
  });
  return batch_;
}

int64_t EnvPool::unstable_count() const {
  int64_t total = 0;
  for (const auto& e : envs_) total += e->unstable_count();
  return total;
}

}  // namespace vild::envs
