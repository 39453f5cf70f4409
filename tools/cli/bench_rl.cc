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
#include "tools/bench/bench_timing.h"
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

// the "time/<phase>_ms" metrics of an update, but the total
void print_phases(std::ostream& os, const Metrics& last) {
  os << "      last update's phases (wall ms):";
  for (const auto& kv : last) {
    if (kv.first.rfind("time/", 0) == 0 && kv.first != "time/update_ms") {
      os << " " << kv.first.substr(5, kv.first.size() - 8) << fmt(" %.2f", kv.second);
    }
  }
  os << "\n";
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

}  // namespace

void bench_rl_updates(std::ostream& os) {
  // without this, glibc mmaps and page-faults every batch-sized temporary (see malloc_tuning.h)
  const bool tuned = tune_malloc_for_tensors();
  const int threads_before = at::get_num_threads();
  at::set_num_threads(1);
  at::manual_seed(0);
  os << "vild bench rl (1 intra-op thread, malloc tuning " << (tuned ? "on" : "unavailable")
     << "): median wall ms [min wall] {median thread-CPU ms}\n";
  // the matmul floor: the update's multiply-adds at this core's best sgemm rate
  const double gflops = best_sgemm_gflops();
  os << fmt("  best single-thread sgemm here: %.1f GFLOP/s", gflops)
     << " (at::mm or nets::gemm_out, kernel " << nets::gemm_kernel_name()
     << "; the\n  floors below divide each update's matmul work by it: a lower bound for one "
        "thread)\n";

  // TRPO: 1000 rows of HalfCheetah size (17 / 6); reference settings, then the subsampled Fisher
  // update_threads 2: the caller plus one worker (results identical, see TrpoConfig)
  const std::vector<std::pair<int, int>> trpo_cases = {{1, 1}, {1, 2}, {5, 1}};
  for (const auto& [stride, threads] : trpo_cases) {
    algo::TrpoConfig cfg;
    cfg.fisher_stride = stride;
    cfg.update_threads = threads;
    algo::Trpo trpo(17, 6, cfg);
    TransitionBatch b = on_policy_batch(trpo, 1000, 17);
    Metrics last;
    Timing t = time_it([&] { last = trpo.update_batch(b, b.reward); }, 2, 15);
    os << fmt("  trpo update   1000 x 17/6      %8.2f ms  [%6.2f] {%6.2f}", t.median_ms, t.min_ms,
              t.cpu_ms)
       << (stride == 1
               ? (threads == 1
                      ? "  (reference full-batch Fisher, 1 update thread; target <= 15 ms)\n"
                      : "  (the same, 2 update threads)\n")
               : "  (fisher_stride 5, 1 update thread)\n");
    print_phases(os, last);
    const double macs = bench::trpo_update_macs({17, 100, 100, 6}, {17, 100, 100, 1}, 1000,
                                                cfg.value_epochs, cfg.cg_iters, stride);
    os << fmt("      matmul floor: %.0f MFLOP = %.2f ms on one thread\n", 2 * macs / 1e6,
              floor_ms(macs, gflops));
  }
  // PPO: the same batch; 80 full-batch epochs unless the KL stop triggers (fixed 80 here)
  {
    algo::PpoConfig cfg;
    cfg.target_kl = 1e9;  // time all 80 epochs
    algo::Ppo ppo(17, 6, cfg);
    TransitionBatch b = on_policy_batch(ppo, 1000, 17);
    Timing t = time_it([&] { ppo.update_batch(b, b.reward); }, 1, 7);
    os << fmt("  ppo update    1000 x 17/6      %8.2f ms  [%6.2f] {%6.2f}", t.median_ms, t.min_ms,
              t.cpu_ms)
       << fmt("  (all 80 epochs, %.3f ms/epoch)\n", t.median_ms / 80);
  }
  // SAC: batch 256 of Humanoid size (376 / 17) from a replay buffer; the update on one and two
  // update threads
  {
    const int64_t n = 5000;
    ReplayBuffer buf(n, 376, 17);
    at::Tensor obs = at::randn({n, 376}), next = at::randn({n, 376});
    at::Tensor act = at::rand({n, 17}) * 2 - 1, rew = at::randn({n});
    std::vector<uint8_t> flags(static_cast<size_t>(n), 0);
    buf.add(obs.data_ptr<float>(), act.data_ptr<float>(), rew.data_ptr<float>(),
            next.data_ptr<float>(), flags.data(), flags.data(), nullptr, n);
    EnvReward reward;
    const std::vector<int> sac_threads = {1, 2};
    for (const int threads : sac_threads) {
      algo::SacConfig cfg;
      cfg.update_threads = threads;
      algo::Sac sac(376, 17, cfg);
      Metrics last;
      Timing t = time_it([&] { last = sac.update(buf, reward); }, 5, 50);
      os << fmt("  sac update    256 x 376/17     %8.2f ms  [%6.2f] {%6.2f}", t.median_ms, t.min_ms,
                t.cpu_ms)
         << (threads == 1 ? "  (1 update thread; target <= 3 ms)\n" : "  (2 update threads)\n");
      print_phases(os, last);
    }
    const double macs = sac_update_macs(376, 17, {100, 100}, 256, 2);
    os << fmt("      matmul floor: %.0f MFLOP = %.2f ms on one thread\n", 2 * macs / 1e6,
              floor_ms(macs, gflops));
    Timing s = time_it([&] { buf.sample(256); }, 5, 200);
    os << fmt("  buffer sample 256 x 376/17     %8.3f ms  [%6.3f]\n", s.median_ms, s.min_ms);
  }
  // batched stochastic actions
  {
    algo::Trpo trpo(17, 6);
    algo::Sac sac(376, 17);
    os << "  batched act(obs, stochastic): envs   trpo 17/6 ms (us/env)   sac 376/17 ms (us/env)\n";
    for (int64_t envs : {1, 2, 4, 8, 16, 32, 64}) {
      at::Tensor o1 = at::randn({envs, 17}), o2 = at::randn({envs, 376});
      Timing a = time_it([&] { trpo.act(o1, false); }, 20, 300);
      Timing b = time_it([&] { sac.act(o2, false); }, 20, 300);
      os << fmt("                                 %4.0f", static_cast<double>(envs))
         << fmt("   %8.4f (%7.2f)", a.median_ms, 1000 * a.median_ms / static_cast<double>(envs))
         << fmt("        %8.4f (%7.2f)\n", b.median_ms,
                1000 * b.median_ms / static_cast<double>(envs));
    }
  }
  at::set_num_threads(threads_before);
}

}  // namespace vild::bench
