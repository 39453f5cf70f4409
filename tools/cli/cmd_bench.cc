// `vild bench envs|rl`: throughput benchmarks (figures, never asserts)
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "envs/bench_envs.h"
#include "tools/cli/cli.h"

namespace vild::cli {

void add_bench_command(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks: print throughput figures");
  bench->require_subcommand(1);
  auto* envs_cmd = bench->add_subcommand(
      "envs", "Env throughput: raw physics limit, Env::step, EnvPool with 1-2 threads and 1-64 envs");
  auto o = std::make_shared<envs::BenchOptions>();
  envs_cmd->add_option("--env", o->env_ids, "Env ids (default: every registered env)");
  envs_cmd->add_option("--seconds", o->seconds_per_measurement, "Seconds per measurement")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  envs_cmd->add_option("--threads", o->pool_threads, "Pool thread counts")->capture_default_str();
  envs_cmd->add_option("--num-envs", o->pool_envs, "Pool sizes")->capture_default_str();
  envs_cmd->callback([o] {
    for (const auto& id : o->env_ids) check_env_id("--env", id);
    envs::print_bench_table(std::cout, envs::bench_envs(*o));
  });
  add_bench_rl_command(*bench);
  add_bench_vild_command(*bench);
}

}  // namespace vild::cli
