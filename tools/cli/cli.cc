#include "tools/cli/cli.h"

#include <cstdio>
#include <exception>
#include <functional>
#include <iostream>

#include <CLI/CLI.hpp>

#include "envs/registry.h"
#include "vild/error.h"
#include "vild/version.h"

namespace vild::cli {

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
  CLI::App app{"vild: imitation learning from demonstrations of mixed, unknown quality (VILD, "
               "ICML 2020) in C++/LibTorch"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vild " + version());
  add_envs_command(app);
  add_rollout_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);  // prints the message; 0 for --help, non-zero for errors
  } catch (const UsageError& e) {
    std::fprintf(stderr, "vild: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vild: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace vild::cli
