#include "vild/greedy_eval.h"

#include <cstring>
#include <utility>

#include <ATen/ATen.h>

#include "envs/env_pool.h"
#include "vild/demonstrations.h"
#include "vild/error.h"
#include "vild/latent_contexts.h"
#include "vild/tensor_bridge.h"

namespace vild {

ActionScaler::ActionScaler(const envs::EnvSpec& spec) : dim_(spec.act_dim) {
  for (int j = 0; j < dim_; ++j) {
    scale_.push_back(0.5f * (spec.act_high[j] - spec.act_low[j]));
    offset_.push_back(0.5f * (spec.act_high[j] + spec.act_low[j]));
  }
}

void ActionScaler::apply(float* a, int64_t n) const {
  for (int64_t i = 0; i < n; ++i)
    for (int j = 0; j < dim_; ++j) a[i * dim_ + j] = offset_[j] + scale_[j] * a[i * dim_ + j];
}

std::vector<double> run_greedy_episodes(envs::EnvPool& pool,
                                        const std::function<at::Tensor(const at::Tensor&)>& act_fn,
                                        const ActionScaler& scaler, bool reseed, EpisodeEnds* ends,
                                        GreedyRecord* record) {
  const int n = pool.num_envs(), obs_dim = pool.spec().obs_dim, act_dim = pool.spec().act_dim;
  std::vector<uint8_t> active(static_cast<size_t>(n), 1);
  std::vector<double> returns(static_cast<size_t>(n), 0.0);
  std::vector<float> actions(static_cast<size_t>(n) * act_dim);
  if (ends) {
    ends->lengths.assign(static_cast<size_t>(n), 0);
    ends->truncated.assign(static_cast<size_t>(n), 0);
  }
  if (record) {
    record->obs.assign(static_cast<size_t>(n), {});
    record->act.assign(static_cast<size_t>(n), {});
    record->reward.assign(static_cast<size_t>(n), {});
  }
  const auto* b = &pool.reset(reseed);
  int remaining = n;
  while (remaining > 0) {
    at::Tensor obs = view_rows(b->obs.data(), n, obs_dim);
    at::Tensor act = act_fn(obs).to(at::kFloat).contiguous();
    VILD_CHECK(act.dim() == 2 && act.size(0) == n && act.size(1) == act_dim,
               "greedy policy returned ", act.sizes(), ", expected [", n, ", ", act_dim, "]");
    std::memcpy(actions.data(), act.data_ptr<float>(), sizeof(float) * actions.size());
    if (record)
      for (int i = 0; i < n; ++i) {
        if (!active[i]) continue;
        const float* o = b->obs.data() + static_cast<size_t>(i) * obs_dim;
        const float* a = actions.data() + static_cast<size_t>(i) * act_dim;
        record->obs[i].insert(record->obs[i].end(), o, o + obs_dim);
        record->act[i].insert(record->act[i].end(), a, a + act_dim);
      }
    scaler.apply(actions.data(), n);
    b = &pool.step(actions.data(), active.data());
    if (record)
      for (int i = 0; i < n; ++i)
        if (active[i]) record->reward[i].push_back(b->reward[i]);
    for (int i = 0; i < n; ++i) {
      if (active[i] && b->done(i)) {
        returns[i] = b->episode_return[i];
        if (ends) {
          ends->lengths[static_cast<size_t>(i)] = b->episode_length[i];
          ends->truncated[static_cast<size_t>(i)] = b->truncated[i] && !b->terminated[i];
        }
        active[i] = 0;
        --remaining;
      }
    }
  }
  return returns;
}

namespace {

// one env per episode, env i seeded with seed + i
envs::EnvPoolOptions fresh_envs(int episodes, uint64_t seed, int threads) {
  envs::EnvPoolOptions po;
  po.num_envs = episodes;
  po.num_threads = threads;
  po.seed = seed;
  return po;
}

}  // namespace

DemoData record_greedy_episodes(const std::string& env_id,
                                const std::function<at::Tensor(const at::Tensor&)>& greedy,
                                int episodes, uint64_t seed, int threads) {
  VILD_CHECK(episodes > 0, "record_greedy_episodes: episodes must be > 0, got ", episodes);
  envs::EnvPool pool(env_id, fresh_envs(episodes, seed, threads));
  ActionScaler scaler(pool.spec());
  GreedyRecord rec;
  run_greedy_episodes(pool, greedy, scaler, true, nullptr, &rec);
  DemoData d;
  d.obs_dim = pool.spec().obs_dim;
  d.act_dim = pool.spec().act_dim;
  for (int i = 0; i < episodes; ++i) {
    d.states.insert(d.states.end(), rec.obs[i].begin(), rec.obs[i].end());
    d.actions.insert(d.actions.end(), rec.act[i].begin(), rec.act[i].end());
    d.rewards.insert(d.rewards.end(), rec.reward[i].begin(), rec.reward[i].end());
    for (size_t t = 0; t < rec.reward[i].size(); ++t)
      d.masks.push_back(t + 1 == rec.reward[i].size() ? 0.0f : 1.0f);
  }
  return d;
}

EvalResult evaluate_greedy(const std::string& env_id,
                           const std::function<at::Tensor(const at::Tensor&)>& greedy,
                           int episodes, uint64_t seed, int threads, int64_t context,
                           int64_t context_dim) {
  VILD_CHECK(context_dim >= 0 && (context_dim == 0 || (context >= 0 && context < context_dim)),
             "evaluate_greedy: context ", context, " with context_dim ", context_dim,
             ", expected 0 <= context < context_dim (or context_dim 0 for a plain policy)");
  envs::EnvPool pool(env_id, fresh_envs(episodes, seed, threads));
  ActionScaler scaler(pool.spec());
  EpisodeEnds ends;
  EvalResult r = summarise_returns(
      0, run_greedy_episodes(pool,
                             context_dim == 0 ? greedy
                                              : with_context_onehot(greedy, context, context_dim),
                             scaler, true, &ends));
  r.lengths = std::move(ends.lengths);
  r.truncated = std::move(ends.truncated);
  return r;
}

}  // namespace vild
