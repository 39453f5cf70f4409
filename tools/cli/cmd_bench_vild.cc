// `vild bench vild`: VILD's update costs on synthetic data of the reference's sizes
#include <iostream>

#include <CLI/CLI.hpp>

#include "tools/bench/bench_vild.h"
#include "tools/cli/cli.h"

namespace vild::cli {

void add_bench_vild_command(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "vild", "Time VILD's full on-policy update (5 reward updates + TRPO, early q_step 10 and "
              "late q_step 1) and one off-policy VILD + SAC step (one torch thread)");
  cmd->callback([] { vild::bench::bench_vild_updates(std::cout); });
}

}  // namespace vild::cli
