// `vild bench vild`: VILD's update costs on synthetic data of the reference's sizes
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "tools/bench/bench_vild.h"
#include "tools/cli/cli.h"

namespace vild::cli {

// --peer, --json, --threads (and --breakdown for `vild bench vild`)
void add_bench_report_options(CLI::App& cmd, bench::BenchOptions& o, bool breakdown) {
  cmd.add_option("--peer", o.peer_file,
                 "The authors' timings (the JSON of ../shared/bench/peer/peer_bench.py --out "
                 "FILE): printed next to ours with the ratio, at the same thread count")
      ->check(CLI::ExistingFile);
  cmd.add_flag("--json", o.json, "One JSON object on stdout (figures keyed by the peer harness's "
                                 "names, each with ms_1_thread and ms_2_threads)");
  cmd.add_option("--threads", o.threads, "Thread settings to time (1 and/or 2)")
      ->check(CLI::Range(1, 2))
      ->capture_default_str();
  if (breakdown)
    cmd.add_flag("--breakdown", o.breakdown,
                 "Also each part: q_psi, omega and reward steps, the gradient penalty, TRPO's "
                 "phases, SAC's forward, critic and actor steps, the Adam steps");
}

void add_bench_vild_command(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "vild", "Time VILD's full on-policy update (5 reward updates + TRPO, early q_step 10 and "
              "late q_step 1) and one off-policy VILD + SAC step, with 1 and 2 threads");
  auto o = std::make_shared<bench::BenchOptions>();
  add_bench_report_options(*cmd, *o, /*breakdown=*/true);
  cmd->callback([o] { vild::bench::bench_vild_updates(std::cout, *o); });
}

}  // namespace vild::cli
