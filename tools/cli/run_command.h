// tools/cli/run_command.h: the skeleton `vild train` and `vild bc` share: the options every run
// has, the run directory (--out / --resume, config.toml), threads and seeds, the demonstrations,
// the summary's config and data entries and the closing line. Each command adds its own options
// and builds its learner and loop in `train`.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "vild/demonstrations.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"
#include "vild/run_loop.h"

namespace CLI {
class App;
}

namespace vild::cli {

/// the options of every run command beside its RunConfig
struct RunOptions {
  std::string method;
  std::vector<std::string> demos;  // files, directories or glob patterns
  bool demo_per_episode = false;   // every episode its own demonstrator (the paper's K = n case)
  std::string out, resume;
  int torch_threads = 1;
};

/// registers the options every run has: --env, --seed, --out, --resume, --demos,
/// --demo-per-episode, --eval-every, --eval-episodes, --final-window, --checkpoint-every,
/// --checkpoint-interval-s, --threads, --async-eval, --torch-threads, --quiet (and --config through
/// add_config_option on the program).
/// `supervised` (`vild bc`): steps are gradient steps, --demos is required.
void add_run_options(CLI::App& cmd, RunOptions& o, RunConfig& loop, bool supervised);

/// a prepared run: its directory, whether it resumes, its demonstrations (empty if not loaded)
/// and the summary entries the skeleton fills (config, demonstrations)
struct RunSetup {
  RunDir dir;
  bool resume = false;
  Demonstrations demos;
  Json extra_summary;
};

/// what the command builds and runs on a prepared run
using RunBuilder = std::function<TrainSummary(RunSetup& setup)>;

/// what one run command (`vild train`, `vild bc`) gives the skeleton; all but `add_options` are
/// called after CLI11 has parsed the command line
struct RunCommand {
  std::function<void(CLI::App& cmd)> add_options;  // the command's own options (and the shared)
  std::function<bool()> load_demos;                // whether the run reads --demos
  std::function<void()> finalize;                  // the command's derived values (may be empty)
  RunBuilder build;                                // builds the learner and loop and runs them
  // the closing line "<label> seed S: final score X (mean of the last N evaluations<note>), ..."
  std::function<std::string()> label, note;
};

/// registers the subcommand `name` of `app`: `command.add_options` (which registers `o` and
/// `loop` among them), CLI11's strict value checks (tools/cli/strict_values.h) and, as its
/// callback, the skeleton: it checks --env, resolves --out / --resume, calls `finalize`, refuses
/// to overwrite a run, writes config.toml (fresh runs), sets torch's threads and seed, loads the
/// demonstrations when `load_demos()`, runs `build` and prints the closing line and the time
/// breakdown. `o` and `loop` must live as long as `app` (the command's functions hold them).
void add_run_command(CLI::App& app, const std::string& name, const std::string& about,
                     RunOptions& o, RunConfig& loop, RunCommand command);

/// `--config FILE` on the program: CLI11's config reading (TOML), each value given to the option
/// of the subcommand being parsed (train, bc) unless the command line sets it
void add_config_option(CLI::App& root);

/// CLI11's config reading for run options on `app`: dotted option names ("--trpo.hidden") kept
/// whole as config.toml writes them (CLI11 otherwise reads "trpo.hidden" as option "hidden" of a
/// section "trpo"), lists of numbers written as one string split, empty values skipped, items
/// routed to the subcommand being parsed
void use_run_config_format(CLI::App& app);

/// `vild train|bc --resume DIR`: the arguments with "--config DIR/config.toml" (unless --config
/// is given) and "--out DIR" (unless --out is given) added; CLI11 then reads the run's options,
/// the command line overriding them
std::vector<std::string> with_resume_config(const std::vector<std::string>& args);

}  // namespace vild::cli
