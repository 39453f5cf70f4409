// `vild bench rl`: one update of each trainer on synthetic data of the reference's sizes
#include <iostream>

#include <CLI/CLI.hpp>

#include "tools/bench/bench_rl.h"
#include "tools/cli/cli.h"

namespace vild::cli {

void add_bench_rl_command(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "rl", "Time one update of TRPO, PPO (1000 samples, 17/6) and SAC (batch 256, 376/17), and "
            "batched action sampling for 1-64 envs (one torch thread)");
  cmd->callback([] { vild::bench::bench_rl_updates(std::cout); });
}

}  // namespace vild::cli
