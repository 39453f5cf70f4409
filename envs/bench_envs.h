// envs/bench_envs.h: environment throughput benchmark (torch-free); `vild bench envs` prints it.
//
// Per env id it measures, in env steps per second:
//   "limit": the raw single-thread physics limit: bare mj_step x frame_skip on one mjData with
//            random ctrl (no observation, reward or Env overhead), restarted from qpos0 every
//            <the env's mean episode length> steps so that it simulates a comparable mix of
//            states; for Box2D/analytic envs, Env::step on one thread (no cheaper entry point)
//   "env":   Env::step on one thread with random actions (auto-reset when an episode ends)
//   "pool":  EnvPool::step with random actions, for each thread count x env count asked for
// ratio_to_limit = steps_per_sec / (the env's limit). Pool ratios above 1 need several threads.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace vild::envs {

struct BenchOptions {
  std::vector<std::string> env_ids;      // empty: every registered env
  double seconds_per_measurement = 0.5;  // wall time of each measurement (> 0)
  std::vector<int> pool_threads = {1, 2};
  std::vector<int> pool_envs = {1, 2, 4, 8, 16, 32, 64};
  uint64_t seed = 0;
};

struct BenchRow {
  std::string env;
  std::string mode;  // "limit", "env" or "pool"
  int threads = 1;
  int envs = 1;
  double steps_per_sec = 0.0;  // env steps (frame_skip physics steps each) per wall second
  double ratio_to_limit = 0.0;
};

/// runs the measurements; throws std::invalid_argument on an unknown id or bad options.
/// Total time is about seconds_per_measurement x (2 + |pool_threads| x |pool_envs|) per env.
std::vector<BenchRow> bench_envs(const BenchOptions& opts);

/// an aligned text table of the rows
std::string format_bench_table(const std::vector<BenchRow>& rows);
void print_bench_table(std::ostream& os, const std::vector<BenchRow>& rows);

}  // namespace vild::envs
