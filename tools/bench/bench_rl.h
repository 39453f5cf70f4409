// tools/bench/bench_rl.h: timings of the RL trainers (wired to `vild bench rl`), torch-free header.
#pragma once

#include <ostream>

#include "tools/bench/bench_report.h"

namespace vild::bench {

/// Times, with 1 and/or 2 threads (options.threads: torch's intra-op threads and the trainers'
/// update threads), one update of each trainer on synthetic data of the reference's sizes (TRPO:
/// 1000 rows, obs 17 / act 6 like HalfCheetah; PPO: 1000 rows, 8 / 2 like LunarLander, all 80
/// epochs; SAC: batch 256, obs 376 / act 17 like Humanoid), one env step's action, and batched
/// stochastic action sampling for 1..64 envs. The table (or JSON) names each figure by the peer
/// harness's benchmark where it has one.
void bench_rl_updates(std::ostream& os, const BenchOptions& options);

}  // namespace vild::bench
