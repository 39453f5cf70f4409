// `vild bench rl`: one update of each trainer on synthetic data of the reference's sizes
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "tools/bench/bench_rl.h"
#include "tools/cli/cli.h"

namespace vild::cli {

void add_bench_rl_command(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "rl", "Time one update of TRPO (1000 samples, 17/6), PPO (1000 samples, 8/2), SAC (batch "
            "256, 376/17), and action sampling, with 1 and 2 threads");
  auto o = std::make_shared<bench::BenchOptions>();
  add_bench_report_options(*cmd, *o, /*breakdown=*/false);
  cmd->callback([o] { vild::bench::bench_rl_updates(std::cout, *o); });
}

}  // namespace vild::cli
