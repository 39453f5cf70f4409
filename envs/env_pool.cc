#include "envs/env_pool.h"

#include <algorithm>
#include <cstring>
#include <sstream>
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
  episode_rng_.assign(n, std::string());
  episode_actions_.assign(n, std::vector<float>());
  for (auto& a : episode_actions_) a.reserve(static_cast<size_t>(spec_.max_episode_steps) * spec_.act_dim);
  // tasks are contiguous chunks of envs: a few per thread balances load without much overhead
  const int tasks = std::min(opts.num_envs, pool_.num_threads() * 4);
  chunk_ = (opts.num_envs + tasks - 1) / tasks;
}

EnvPool::~EnvPool() = default;

const PoolBatch& EnvPool::reset(bool reseed) {
  const int n = num_envs(), od = spec_.obs_dim;
  const int tasks = (n + chunk_ - 1) / chunk_;
  pool_.run(tasks, [&](int t) {
    for (int i = t * chunk_; i < std::min(n, (t + 1) * chunk_); ++i) {
      if (reseed) envs_[i]->seed(seed_ + static_cast<uint64_t>(i));
      episode_rng_[i] = envs_[i]->rng().to_string();
      episode_actions_[i].clear();
      envs_[i]->reset(batch_.obs.data() + static_cast<size_t>(i) * od);
      batch_.reward[i] = 0.f;
      batch_.terminated[i] = batch_.truncated[i] = batch_.unstable[i] = 0;
      running_return_[i] = 0.0;
    }
  });
  return batch_;
}

const PoolBatch& EnvPool::step(const float* actions, const uint8_t* active) {
  const int n = num_envs(), od = spec_.obs_dim, ad = spec_.act_dim;
  const int tasks = (n + chunk_ - 1) / chunk_;
  pool_.run(tasks, [&](int t) {
    for (int i = t * chunk_; i < std::min(n, (t + 1) * chunk_); ++i) {
      if (active && !active[i]) continue;
      float* obs = batch_.obs.data() + static_cast<size_t>(i) * od;
      Env& env = *envs_[i];
      const float* act = actions + static_cast<size_t>(i) * ad;
      const StepResult r = env.step(act, obs);
      episode_actions_[i].insert(episode_actions_[i].end(), act, act + ad);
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
        episode_rng_[i] = env.rng().to_string();
        episode_actions_[i].clear();
        env.reset(obs);
      }
    }
  });
  return batch_;
}

std::string EnvPool::save_state() const {
  std::ostringstream os;
  os.precision(9);
  os << "envpool1 " << spec_.id << ' ' << num_envs() << '\n';
  for (int i = 0; i < num_envs(); ++i) {
    os << episode_rng_[i] << '\n' << episode_actions_[i].size();
    // actions as exact hex floats
    for (float a : episode_actions_[i]) os << ' ' << std::hexfloat << a << std::defaultfloat;
    os << '\n';
  }
  return os.str();
}

void EnvPool::load_state(const std::string& state) {
  std::istringstream is(state);
  std::string tag, id;
  int n = 0;
  is >> tag >> id >> n;
  if (tag != "envpool1" || id != spec_.id || n != num_envs())
    throw std::invalid_argument("EnvPool::load_state: state is for '" + id + "' with " +
                                std::to_string(n) + " envs, this pool runs '" + spec_.id +
                                "' with " + std::to_string(num_envs()) +
                                " envs (resume with the same --env and --num-envs)");
  std::string line;
  std::getline(is, line);
  std::vector<std::string> rngs(static_cast<size_t>(n));
  std::vector<std::vector<float>> acts(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::getline(is, rngs[i]);
    size_t count = 0;
    is >> count;
    acts[i].resize(count);
    for (auto& a : acts[i]) {
      std::string tok;
      is >> tok;
      a = std::strtof(tok.c_str(), nullptr);
    }
    std::getline(is, line);
    if (!is || count % static_cast<size_t>(spec_.act_dim) != 0)
      throw std::invalid_argument("EnvPool::load_state: truncated or corrupt state for env " +
                                  std::to_string(i));
  }
  const int od = spec_.obs_dim, ad = spec_.act_dim;
  pool_.run(n, [&](int i) {
    Env& env = *envs_[i];
    float* obs = batch_.obs.data() + static_cast<size_t>(i) * od;
    env.rng().from_string(rngs[i]);
    episode_rng_[i] = rngs[i];
    env.reset(obs);
    running_return_[i] = 0.0;
    episode_actions_[i].clear();
    const size_t steps = acts[i].size() / static_cast<size_t>(ad);
    for (size_t t = 0; t < steps; ++t) {
      const float* act = acts[i].data() + t * ad;
      const StepResult r = env.step(act, obs);
      episode_actions_[i].insert(episode_actions_[i].end(), act, act + ad);
      running_return_[i] += r.reward;
      if (r.terminated || r.truncated)
        throw std::invalid_argument("EnvPool::load_state: replay of env " + std::to_string(i) +
                                    " ended its episode early (state from another build?)");
    }
    batch_.terminated[i] = batch_.truncated[i] = batch_.unstable[i] = 0;
  });
}

int64_t EnvPool::unstable_count() const {
  int64_t total = 0;
  for (const auto& e : envs_) total += e->unstable_count();
  return total;
}

}  // namespace vild::envs
