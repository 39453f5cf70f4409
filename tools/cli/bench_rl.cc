// the RL benchmark behind `vild bench rl` (declared in tools/bench/bench_rl.h)
#include "tools/bench/bench_rl.h"

#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <ATen/TensorOperators.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "algorithms/rl/ppo.h"
#include "algorithms/rl/sac.h"
#include "algorithms/rl/trpo.h"
#include "nets/gemm.h"
#include "tools/bench/bench_floor.h"
#include "tools/bench/bench_report.h"
#include "tools/bench/bench_timing.h"
#include "vild/error.h"
#include "vild/malloc_tuning.h"
#include "vild/replay_buffer.h"
#include "vild/reward_function.h"

namespace vild::bench {

namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}

// a batch of whole episodes in time order, actions from the trainer's policy
TransitionBatch on_policy_batch(RlTrainer& t, int64_t n, int obs_dim) {
  TransitionBatch b;
  b.obs = at::randn({n, obs_dim});
  b.next_obs = at::randn({n, obs_dim});
  b.act = t.act(b.obs, false);
  b.reward = at::randn({n});
  b.terminated = at::zeros({n});
  b.truncated = at::zeros({n});
  b.truncated[n - 1] = 1;
  return b;
}

void time_trainers(BenchReport& out, int threads) {
  // TRPO: 1000 rows of HalfCheetah size (17 / 6); reference settings, then the subsampled Fisher
  for (int stride : {1, 5}) {
    algo::TrpoConfig cfg;
    cfg.fisher_stride = stride;
    cfg.update_threads = threads;
    algo::Trpo trpo(17, 6, cfg);
    TransitionBatch b = on_policy_batch(trpo, 1000, 17);
    Metrics last;
    const Timing t = time_it([&] { last = trpo.update_batch(b, b.reward); }, 2, 15);
    const std::string key = stride == 1 ? "trpo_update_halfcheetah_1000"
                                        : "trpo_update_halfcheetah_1000_fisher_stride5";
    out.set(key,
            stride == 1 ? "TRPO update, 1000 x 17/6 (reference full-batch Fisher)"
                        : "TRPO update, 1000 x 17/6, fisher_stride 5 (a deviation)",
            threads, t.median_ms);
    if (stride == 1) out.set_phases(key, "TRPO", threads, last);
  }
  // PPO: LunarLander sizes (8 / 2, relu), 1000 rows, all 80 full-batch epochs (as the
  // reference's run, whose KL never triggered the early stop)
  {
    algo::PpoConfig cfg;
    cfg.target_kl = 1e9;
    algo::Ppo ppo(8, 2, cfg);
    TransitionBatch b = on_policy_batch(ppo, 1000, 8);
    const Timing t = time_it([&] { ppo.update_batch(b, b.reward); }, 1, 7);
    out.set("ppo_update_lunarlander_1000", "PPO update, 1000 x 8/2, all 80 epochs", threads,
            t.median_ms);
  }
  // SAC: batch 256 of Humanoid size (376 / 17) from a replay buffer
  {
    const int64_t n = 5000;
    ReplayBuffer buf(n, 376, 17);
    at::Tensor obs = at::randn({n, 376}), next = at::randn({n, 376});
    at::Tensor act = at::rand({n, 17}) * 2 - 1, rew = at::randn({n});
    std::vector<uint8_t> flags(static_cast<size_t>(n), 0);
    buf.add(obs.data_ptr<float>(), act.data_ptr<float>(), rew.data_ptr<float>(),
            next.data_ptr<float>(), flags.data(), flags.data(), nullptr, n);
    EnvReward reward;
    algo::SacConfig cfg;
    cfg.update_threads = threads;
    algo::Sac sac(376, 17, cfg);
    Metrics last;
    const Timing t = time_it([&] { last = sac.update(buf, reward); }, 5, 50);
    out.set("sac_update_humanoid_256", "SAC update, batch 256 x 376/17 (with the sample)",
            threads, t.median_ms);
    out.set_phases("sac_update_humanoid_256", "SAC", threads, last);
    out.set("replay_sample_humanoid_256", "replay buffer sample, 256 x 376/17", threads,
            time_it([&] { buf.sample(256); }, 5, 200).median_ms);
    // the same from a full 1M-row buffer (a Humanoid run's, 3 GB): each row a random access into
    // memory far larger than the caches and, with small pages, the TLB's reach
    {
      const int64_t capacity = 1000000;
      ReplayBuffer full(capacity, 376, 17);
      for (int64_t r = 0; r < capacity; r += n)
        full.add(obs.data_ptr<float>(), act.data_ptr<float>(), rew.data_ptr<float>(),
                 next.data_ptr<float>(), flags.data(), flags.data(), nullptr,
                 std::min(n, capacity - r));
      out.set("replay_sample_humanoid_256_1m", "replay buffer sample, 256 x 376/17 of 1M rows",
              threads, time_it([&] { full.sample(256); }, 20, 500).median_ms);
    }
  }
  // one env step's action (1 x obs, stochastic)
  {
    algo::Trpo trpo(17, 6);
    algo::Sac sac(376, 17);
    at::Tensor o1 = at::randn({1, 17}), o2 = at::randn({1, 376});
    out.set("act_trpo_halfcheetah", "one env step's action, TRPO 17/6", threads,
            time_it([&] { trpo.act(o1, false); }, 20, 300).median_ms);
    out.set("act_sac_humanoid", "one env step's action, SAC 376/17", threads,
            time_it([&] { sac.act(o2, false); }, 20, 300).median_ms);
  }
}

// batched stochastic actions, per env (one thread)
std::vector<std::string> batched_act_lines() {
  algo::Trpo trpo(17, 6);
  algo::Sac sac(376, 17);
  std::vector<std::string> lines = {
      "batched act(obs, stochastic), 1 thread: envs   trpo 17/6 ms (us/env)   sac 376/17 ms "
      "(us/env)"};
  for (int64_t envs : {1, 2, 4, 8, 16, 32, 64}) {
    at::Tensor o1 = at::randn({envs, 17}), o2 = at::randn({envs, 376});
    Timing a = time_it([&] { trpo.act(o1, false); }, 20, 300);
    Timing b = time_it([&] { sac.act(o2, false); }, 20, 300);
    lines.push_back(fmt("                                          %4.0f", static_cast<double>(envs)) +
                    fmt("   %8.4f (%7.2f)", a.median_ms,
                        1000 * a.median_ms / static_cast<double>(envs)) +
                    fmt("        %8.4f (%7.2f)", b.median_ms,
                        1000 * b.median_ms / static_cast<double>(envs)));
  }
  return lines;
}

}  // namespace

void bench_rl_updates(std::ostream& os, const BenchOptions& options) {
  // without this, glibc mmaps and page-faults every batch-sized temporary (see malloc_tuning.h)
  const bool tuned = tune_malloc_for_tensors();
  BenchReport report("vild bench rl: one update of each trainer on synthetic data of the "
                     "reference's sizes",
                     options);
  report.load_peer();
  const int threads_before = at::get_num_threads();
  const double gflops = best_sgemm_gflops();
  for (int threads : options.threads) {
    at::set_num_threads(1);  // the second thread is an update thread (see bench_vild.cc)
    at::manual_seed(0);
    time_trainers(report, threads);
  }
  at::set_num_threads(1);
  const std::vector<std::string> act_lines = options.json ? std::vector<std::string>{}
                                                          : batched_act_lines();
  at::set_num_threads(threads_before);
  const algo::TrpoConfig tc;
  report.note(std::string("threads: the TRPO / SAC update threads (torch intra-op threads 1); "
                          "malloc tuning ") +
              (tuned ? "on" : "unavailable"));
  report.note(fmt("best single-thread sgemm here: %.1f GFLOP/s (kernel ", gflops) +
              nets::gemm_kernel_name() +
              fmt("); matmul floors on one thread: TRPO %.2f ms, SAC %.2f ms",
                  floor_ms(bench::trpo_update_macs({17, 100, 100, 6}, {17, 100, 100, 1}, 1000,
                                                   tc.value_epochs, tc.cg_iters, 1),
                           gflops),
                  floor_ms(sac_update_macs(376, 17, {100, 100}, 256, 2), gflops)));
  for (const auto& l : act_lines) report.note(l);
  if (options.json)
    os << report.json();
  else
    report.print(os);
}

}  // namespace vild::bench
