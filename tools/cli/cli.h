// tools/cli/cli.h: the `vild` command-line program. Each subcommand lives in its own cmd_*.cc.
#pragma once

#include <string>
#include <vector>

namespace CLI {
class App;
}
namespace vild::bench {
struct BenchOptions;
}

namespace vild::cli {

/// runs the program; returns the exit code (0 ok, 1 runtime error, 2 usage error)
int run(int argc, char** argv);

// subcommand registration (each defined in its cmd_*.cc)
void add_envs_command(CLI::App& app);
void add_rollout_command(CLI::App& app);
void add_data_command(CLI::App& app);
void add_check_env_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_reward_command(CLI::App& app);
void add_collect_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
void add_bc_command(CLI::App& app);
/// `vild bench rl` (tools/cli/bench_rl.cc)
void add_bench_rl_command(CLI::App& bench);
/// the options both `vild bench rl` and `vild bench vild` take (--peer, --json, --threads; and
/// --breakdown where `breakdown`)
void add_bench_report_options(CLI::App& cmd, bench::BenchOptions& options, bool breakdown);
void add_bench_vild_command(CLI::App& bench);

/// the known env ids as "A, B, C"
std::string known_env_ids();
/// "a, b, c"
std::string join(const std::vector<std::string>& items, const std::string& sep);
/// throws a usage error naming the option if the env id is unknown
void check_env_id(const std::string& option, const std::string& id);

/// a usage error: printed with the program's usage hint, exit code 2
struct UsageError : std::exception {
  explicit UsageError(std::string m) : msg(std::move(m)) {}
  const char* what() const noexcept override { return msg.c_str(); }
  std::string msg;
};

}  // namespace vild::cli
