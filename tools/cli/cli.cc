#include "tools/cli/cli.h"

#include "tools/cli/run_command.h"
#include "tools/cli/strict_values.h"

#include <cstdio>
#include <exception>
#include <algorithm>
#include <iostream>

#include <CLI/CLI.hpp>

#include "envs/registry.h"
#include "vild/blas_info.h"
#include "vild/error.h"
#include "vild/malloc_tuning.h"
#include "vild/seeding.h"
#include "vild/stop_signal.h"
#include "vild/version.h"

namespace vild::cli {

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string s;
  for (const auto& x : items) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string known_env_ids() {
  std::string s;
  for (const auto& id : envs::registered_env_ids()) s += (s.empty() ? "" : ", ") + id;
  return s;
}

void check_env_id(const std::string& option, const std::string& id) {
  if (!envs::is_registered(id))
    throw UsageError(option + ": unknown env id '" + id + "'; accepted: " + known_env_ids());
}

int run(int argc, char** argv) {
  tune_malloc_for_tensors();
  CLI::App app{"vild: imitation learning from demonstrations of mixed, unknown quality (VILD, "
               "ICML 2020) in C++/LibTorch"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vild " + version() + "\nBLAS: " + blas_description());
  add_envs_command(app);
  add_rollout_command(app);
  add_data_command(app);
  add_check_env_command(app);
  add_bench_command(app);
  add_train_command(app);
  add_eval_command(app);
  add_reward_command(app);
  add_collect_command(app);
  add_export_command(app);
  add_experiment_command(app);
  add_bc_command(app);
  add_config_option(app);
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    check_train_command_line(app, args);  // --config file, options of another algo/method
    if (!args.empty() && (args[0] == "train" || args[0] == "bc")) args = with_resume_config(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vild: error: %s\n", e.what());
    return 2;
  }
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments in reverse order
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    // prints the message; 0 for --help, CLI11's usage errors (100-127) become 2, a command's own
    // exit code (CLI::RuntimeError, e.g. `experiment run-one`'s 75) is kept
    const int code = app.exit(e);
    return code >= 100 && code <= 127 ? 2 : code;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "vild: error: %s\n", e.what());
    return 2;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "vild: %s\n", e.what());
    return e.exit_code();  // 130 SIGINT, 143 SIGTERM (vild/stop_signal.h)
  } catch (const std::exception& e) {
    // torch's errors carry a C++ backtrace after the message: keep the message only
    std::string msg = e.what();
    const auto cut = msg.find("\nException raised from");
    if (cut != std::string::npos) msg = msg.substr(0, cut);
    std::fprintf(stderr, "vild: error: %s\n", msg.c_str());
    return 1;
  }
  return 0;
}

}  // namespace vild::cli
