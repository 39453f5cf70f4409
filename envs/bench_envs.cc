#include "envs/bench_envs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <random>
#include <stdexcept>

#include "envs/env_pool.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"

namespace vild::envs {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// calls step(k) (which performs `per_call` env steps) until `seconds` have passed; steps/s
template <typename StepFn>
double time_loop(double seconds, int per_call, StepFn&& step) {
  // warm up (caches, first contacts, thread wake-up)
  for (int k = 0; k < 8; ++k) step(k);
  int64_t calls = 0;
  const auto start = Clock::now();
  double elapsed = 0.0;
  int check_every = 1;
  while (true) {
    for (int k = 0; k < check_every; ++k) step(static_cast<int>(calls++));
    elapsed = seconds_since(start);
    if (elapsed >= seconds) break;
    // check the clock about every millisecond
    if (elapsed * 1000.0 < static_cast<double>(calls))
      check_every = std::max(1, check_every / 2);
    else
      check_every = std::min(check_every * 2, 1 << 16);
  }
  return static_cast<double>(calls) * per_call / elapsed;
}

/// a ring of pre-drawn random actions in the env's bounds (drawing is not what we measure)
std::vector<float> random_actions(const EnvSpec& spec, int rows, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::vector<float> a(static_cast<size_t>(rows) * spec.act_dim);
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < spec.act_dim; ++i) {
      std::uniform_real_distribution<float> u(spec.act_low[static_cast<size_t>(i)],
                                              spec.act_high[static_cast<size_t>(i)]);
      a[static_cast<size_t>(r) * spec.act_dim + i] = u(gen);
    }
  return a;
}

constexpr int kActionRing = 1024;

struct EnvMeasurement {
  double steps_per_sec = 0.0;
  double mean_episode_length = 0.0;  // of the episodes that ended during the measurement
};

EnvMeasurement measure_env(const std::string& id, const BenchOptions& opts) {
  auto env = make_env(id);
  const EnvSpec& spec = env->spec();
  const auto actions = random_actions(spec, kActionRing, opts.seed);
  std::vector<float> obs(static_cast<size_t>(spec.obs_dim));
  env->reset(obs.data(), opts.seed);
  int64_t episodes = 0, episode_steps = 0;
  EnvMeasurement out;
  out.steps_per_sec = time_loop(opts.seconds_per_measurement, 1, [&](int k) {
    const float* a = actions.data() + static_cast<size_t>(k % kActionRing) * spec.act_dim;
    const StepResult r = env->step(a, obs.data());
    if (r.terminated || r.truncated) {
      ++episodes;
      episode_steps += env->elapsed_steps();
      env->reset(obs.data());
    }
  });
  out.mean_episode_length = episodes > 0 ? static_cast<double>(episode_steps) / episodes
                                         : static_cast<double>(spec.max_episode_steps);
  return out;
}

/// bare physics; restarts every `episode_length` steps, the env's mean episode length, so that
/// the limit sees the same mix of standing and fallen states as Env::step (which resets on
/// termination) rather than a model lying on the floor with many contacts
double measure_limit(const std::string& id, const BenchOptions& opts, double episode_length) {
  auto env = make_env(id);
  auto* mj = dynamic_cast<MujocoEnv*>(env.get());
  if (!mj) return measure_env(id, opts).steps_per_sec;
  const mjModel* m = mj->model();
  mjData* d = mj_makeData(m);
  if (!d) throw std::runtime_error("bench_envs: mj_makeData failed for " + id);
  const EnvSpec& spec = env->spec();
  const auto actions = random_actions(spec, kActionRing, opts.seed);
  const int frame_skip = spec.frame_skip;
  const int restart = std::max(1, static_cast<int>(std::lround(episode_length)));
  int steps = 0;
  double sps = 0.0;
  try {
    sps = time_loop(opts.seconds_per_measurement, 1, [&](int k) {
      const float* a = actions.data() + static_cast<size_t>(k % kActionRing) * spec.act_dim;
      for (int i = 0; i < m->nu; ++i) d->ctrl[i] = a[i];
      for (int s = 0; s < frame_skip; ++s) mj_step(m, d);
      if (++steps >= restart) {
        mj_resetData(m, d);
        steps = 0;
      }
    });
  } catch (...) {
    mj_deleteData(d);
    throw;
  }
  mj_deleteData(d);
  return sps;
}

double measure_pool(const std::string& id, int threads, int num_envs, const BenchOptions& opts) {
  EnvPoolOptions po;
  po.num_envs = num_envs;
  po.num_threads = threads;
  po.seed = opts.seed;
  EnvPool pool(id, po);
  const EnvSpec& spec = pool.spec();
  constexpr int kBatches = 64;
  const auto actions = random_actions(spec, kBatches * num_envs, opts.seed + 1);
  pool.reset();
  const size_t stride = static_cast<size_t>(num_envs) * spec.act_dim;
  return time_loop(opts.seconds_per_measurement, num_envs, [&](int k) {
    pool.step(actions.data() + static_cast<size_t>(k % kBatches) * stride);
  });
}

}  // namespace

std::vector<BenchRow> bench_envs(const BenchOptions& opts) {
  if (!(opts.seconds_per_measurement > 0.0))
    throw std::invalid_argument("bench_envs: seconds_per_measurement must be > 0, got " +
                                std::to_string(opts.seconds_per_measurement) + " (set --seconds)");
  for (int t : opts.pool_threads)
    if (t < 1)
      throw std::invalid_argument("bench_envs: pool thread counts must be >= 1, got " +
                                  std::to_string(t) + " (set --threads)");
  for (int n : opts.pool_envs)
    if (n < 1)
      throw std::invalid_argument("bench_envs: pool env counts must be >= 1, got " +
                                  std::to_string(n) + " (set --num-envs)");
  std::vector<std::string> ids = opts.env_ids.empty() ? registered_env_ids() : opts.env_ids;
  for (const auto& id : ids)
    if (!is_registered(id)) make_env(id);  // throws the registry's message naming known ids

  std::vector<BenchRow> rows;
  for (const auto& id : ids) {
    const EnvMeasurement single = measure_env(id, opts);
    const double limit = measure_limit(id, opts, single.mean_episode_length);
    auto add = [&](const std::string& mode, int threads, int envs, double sps) {
      rows.push_back({id, mode, threads, envs, sps, limit > 0 ? sps / limit : 0.0});
    };
    add("limit", 1, 1, limit);
    add("env", 1, 1, single.steps_per_sec);
    for (int t : opts.pool_threads)
      for (int n : opts.pool_envs) add("pool", t, n, measure_pool(id, t, n, opts));
  }
  return rows;
}

std::string format_bench_table(const std::vector<BenchRow>& rows) {
  size_t w = 3;
  for (const auto& r : rows) w = std::max(w, r.env.size());
  std::string out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-*s  %-5s  %7s  %4s  %14s  %8s\n", static_cast<int>(w), "env",
                "mode", "threads", "envs", "steps/s", "x limit");
  out += line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof(line), "%-*s  %-5s  %7d  %4d  %14.0f  %8.3f\n", static_cast<int>(w),
                  r.env.c_str(), r.mode.c_str(), r.threads, r.envs, r.steps_per_sec,
                  r.ratio_to_limit);
    out += line;
  }
  return out;
}

void print_bench_table(std::ostream& os, const std::vector<BenchRow>& rows) {
  os << format_bench_table(rows);
}

}  // namespace vild::envs
