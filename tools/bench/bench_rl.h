// tools/bench/bench_rl.h: timings of the RL trainers (wired to `vild bench rl`), torch-free header.
#pragma once

#include <ostream>

namespace vild::bench {

/// Times, with one intra-op thread, one update of each trainer on synthetic data of the
/// reference's sizes (TRPO and PPO: 1000 rows, obs 17 / act 6 like HalfCheetah; SAC: batch 256,
/// obs 376 / act 17 like Humanoid) and batched stochastic action sampling for 1..64 envs.
/// Prints a table of medians (ms; us per env-step for sampling) to `os`.
void bench_rl_updates(std::ostream& os);

}  // namespace vild::bench
