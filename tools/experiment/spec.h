// tools/experiment/spec.h: an experiment spec (a JSON file in tools/experiments/) and its runs.
//
// A spec names the tasks (env + noise type + dataset), the methods (the `vild` subcommand and the
// extra arguments that select the method), the steps and the seeds; every task x method x seed is
// one run, i.e. one `vild train|bc ... --out <dir>/runs/<task>/<method>/seed<S>` process. The
// method -> command line mapping is data: nothing in C++ knows what "vild" or "gail" means.
// docs/experiments.md describes every field.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "vild/json_io.h"

namespace vild::experiment {

struct TaskSpec {
  std::string id, name, env, noise;
  std::vector<double> levels;        // noise levels of the demonstrators, in file order
  std::vector<std::string> demos;    // resolved demonstration files (empty: no data)
  std::vector<double> cov_true;      // true covariance per demonstrator (empty: unknown)
  std::vector<std::string> args;     // extra arguments for every run of the task
  int64_t steps = 0;                 // 0: the spec's
};

struct MethodSpec {
  std::string id, name;
  std::string command = "train";     // the vild subcommand: train or bc
  std::vector<std::string> args;     // e.g. ["--method", "vild", "--is", "truncated"]
  int64_t steps = 0;                 // 0: the task's / spec's
};

struct RunSpec {
  std::string id;                    // "<task>/<method>/seed<S>"
  std::string task, method;          // ids
  uint64_t seed = 0;
  int64_t steps = 0;
  std::string dir;                   // the run directory
  std::vector<std::string> start_args;   // argv[1..] of the fresh run (command first)
  std::vector<std::string> resume_args;  // argv[1..] continuing it from its checkpoint
};

struct ExperimentSpec {
  std::string name, description, figure;
  std::vector<uint64_t> seeds;
  int64_t steps = 0;
  int final_window = 100;
  std::vector<TaskSpec> tasks;
  std::vector<MethodSpec> methods;
  std::map<std::string, std::vector<std::string>> common_args;  // per command
  std::vector<std::string> figures;  // "curves", "covariance", "contexts"
  Json raw;                          // the spec as read (copied to <out>/spec.json)

  const TaskSpec& task(const std::string& id) const;
  const MethodSpec& method(const std::string& id) const;
};

struct SpecContext {
  std::string data_dir;  // ${data}; empty: $VILD_DATA, else datasets/vild/TRAJ_h5 in vild::shared_data_dir()
  std::string out_dir;   // ${out}
  std::string spec_dir;  // ${spec_dir} (the directory of the spec file)
};

/// parses a spec (strict: unknown keys are errors naming the key and the accepted ones)
ExperimentSpec parse_spec(const Json& j, const SpecContext& ctx);
/// reads SPEC (a path, or a name in tools/experiments/ such as "tiny")
ExperimentSpec load_spec(const std::string& path, SpecContext ctx, std::string* resolved_path = nullptr);

/// every run of the spec in schedule order (seed-major: all tasks and methods of the first seed
/// first, so partial results cover every method); `vild` arguments of each run
std::vector<RunSpec> expand_runs(const ExperimentSpec& spec, const std::string& out_dir);

/// the value of `flag` in a run's arguments, `--flag v` or `--flag=v` ("" if absent; the last one
/// wins, as with CLI11)
std::string arg_value(const std::vector<std::string>& args, const std::string& flag);

/// replaces ${name} in `s` by vars[name]; throws naming an unknown variable
std::string substitute(const std::string& s, const std::map<std::string, std::string>& vars);

/// "0.01" for 0.01 (the reference's %.2f file-name format)
std::string format_level(double level);

}  // namespace vild::experiment
