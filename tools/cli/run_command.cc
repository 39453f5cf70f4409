#include "tools/cli/run_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "envs/registry.h"
#include "tools/cli/cli.h"
#include "tools/cli/strict_values.h"
#include "vild/error.h"
#include "vild/run_lock.h"
#include "vild/seeding.h"
#include "vild/time_account.h"

namespace vild::cli {

namespace {

// a character no option name holds: "trpo.hidden" stays one name
constexpr char kNoSeparator = '\x1f';

// CLI11 reads a config file at the top level of the program, and a run's config.toml holds its
// command's options without a section: each item goes to the subcommand being parsed (or, for an
// app without subcommands such as `vild eval`'s reading of a run's config, to the app itself)
class RunConfigFormat : public CLI::ConfigBase {
 public:
  explicit RunConfigFormat(const CLI::App* root) : root_(root) { parentSeparator(kNoSeparator); }
  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
    const auto parsed = root_->get_subcommands();
    const CLI::App* target = parsed.empty() ? root_ : parsed.front();
    std::vector<CLI::ConfigItem> out_items;
    for (auto& item : CLI::ConfigBase::from_config(input)) {
      // an empty value is an option without a default left unset (config_to_str writes
      // il.hidden="")
      if (std::all_of(item.inputs.begin(), item.inputs.end(),
                      [](const std::string& v) { return v.empty(); }))
        continue;
      // a TOML section is the options' prefix: [sac] tau = 0.01 is --sac.tau (the
      // "parents" CLI11 sees are the subcommand alone)
      if (!item.parents.empty()) {
        std::string prefix;
        for (const auto& p : item.parents) prefix += p + ".";
        item.name = prefix + item.name;
        item.parents.clear();
      }
      // config_to_str writes a list of numbers as one string ("100 100"); text lists (--demos)
      // are written as TOML arrays and stay whole
      const CLI::Option* opt = target->get_option_no_throw("--" + item.name);
      if (opt && opt->get_items_expected_max() > 1 && item.inputs.size() == 1 &&
          opt->get_type_name().find("TEXT") == std::string::npos) {
        std::istringstream words(item.inputs[0]);
        item.inputs.clear();
        for (std::string w; words >> w;) item.inputs.push_back(w);
      }
      if (target != root_) item.parents.insert(item.parents.begin(), target->get_name());
      out_items.push_back(std::move(item));
    }
    return out_items;
  }

 private:
  const CLI::App* root_;
};

}  // namespace

void use_run_config_format(CLI::App& app) {
  app.config_formatter(std::make_shared<RunConfigFormat>(&app));
}

void add_config_option(CLI::App& root) {
  use_run_config_format(root);
  root.allow_config_extras(CLI::config_extras_mode::error);  // a misspelt option is an error
  root.set_config("--config", "",
                  "train, bc: TOML file of options (a run's config.toml works; --resume DIR reads "
                  "DIR/config.toml); flags override it");
}

void add_run_options(CLI::App& cmd, RunOptions& o, RunConfig& l, bool supervised) {
  const std::string unit = supervised ? "gradient steps" : "env steps";
  cmd.add_option(
         "--env", l.env_id,
         supervised ? "Gym id of the evaluation env (see `vild envs`)" : "Gym id (see `vild envs`)")
      ->required();
  cmd.add_option("--seed", l.seed, "Seed (the paper runs seeds 1..5)")->capture_default_str();
  cmd.add_option("--out", o.out,
                 "Run directory (config.toml, progress.csv, summary.json, checkpoints/)");
  cmd.add_option("--resume", o.resume,
                 "Continue the run in this directory from its latest checkpoint");
  auto* demos = cmd.add_option("--demos", o.demos,
                               "Demonstration files, directories or glob patterns (HDF5)");
  if (supervised) demos->required();
  cmd.add_flag("--demo-per-episode", o.demo_per_episode,
               "Every demonstration episode is its own demonstrator (default: one per file)");
  auto* eval_every =
      cmd.add_option("--eval-every", l.eval_every,
                     supervised ? "Evaluate every E gradient steps (before that step's update)"
                                : "Evaluate every E env steps (0: steps / 1000)");
  if (supervised)
    eval_every->check(CLI::PositiveNumber)->capture_default_str();
  else
    eval_every->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd.add_option(
         "--eval-episodes", l.eval_episodes,
         supervised ? "Greedy test episodes per evaluation" : "Greedy episodes per evaluation")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--final-window", l.final_window, "Final score = mean of the last W evaluations")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--checkpoint-every", l.checkpoint_every,
                 "Checkpoint every C " + unit + " (0: 10 E)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option(
         "--checkpoint-interval-s", l.checkpoint_min_interval_s,
         "At most one checkpoint per this many wall seconds (the final one is always written)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--threads", l.threads,
                 supervised ? "Evaluation env pool threads" : "Env pool threads")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--async-eval", l.async_eval,
                 "Evaluate on a second thread while training goes on (same returns): auto (when "
                 "--threads >= 2), on or off")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, int>{{"auto", -1}, {"on", 1}, {"off", 0}}, CLI::ignore_case))
      ->default_str("auto");
  cmd.add_option("--torch-threads", o.torch_threads, "Torch intra-op threads (0: all cores)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("!--quiet", l.progress, "No live progress line");
  // --config is the program's (add_config_option): it falls through to there
  cmd.fallthrough();
  use_run_config_format(cmd);  // an app reading a run's config.toml itself (vild eval)
}

std::vector<std::string> with_resume_config(const std::vector<std::string>& args) {
  std::string resume;
  bool config = false, out = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--resume" && i + 1 < args.size()) resume = args[i + 1];
    if (a.rfind("--resume=", 0) == 0) resume = a.substr(9);
    config = config || a == "--config" || a.rfind("--config=", 0) == 0;
    out = out || a == "--out" || a.rfind("--out=", 0) == 0;
  }
  if (resume.empty()) return args;
  std::vector<std::string> more = args;
  if (!config) {
    const std::string file = resume + "/config.toml";
    if (!file_exists(file))
      throw UsageError("--resume: cannot read '" + file + "' (is it a run directory?)");
    more.insert(more.end(), {"--config", file});
  }
  if (!out) more.insert(more.end(), {"--out", resume});
  return more;
}

namespace {

void run_command(CLI::App& cmd, RunOptions& o, RunConfig& loop, const RunCommand& command) {
  check_env_id("--env", loop.env_id);
  RunSetup run;
  run.resume = !o.resume.empty();
  if (run.resume && o.out.empty()) o.out = o.resume;
  if (o.out.empty()) throw UsageError("--out: a run directory is required (or --resume DIR)");
  if (run.resume &&
      std::filesystem::weakly_canonical(o.out) != std::filesystem::weakly_canonical(o.resume))
    throw UsageError("--resume and --out name different directories");
  if (command.finalize) command.finalize();
  run.dir = RunDir{o.out};
  if (!run.resume && file_exists(run.dir.latest_checkpoint()))
    throw UsageError("--out '" + o.out + "' already holds a run; continue it with --resume " +
                     o.out + " or choose another directory");
  run.dir.create();
  const RunLock run_lock = lock_run_dir(run.dir.root);  // one writer per run directory
  if (!run.resume) atomic_write_file(run.dir.config(), cmd.config_to_str(true, false));
  set_torch_threads(o.torch_threads);
  seed_torch(derive_seed(loop.seed, "torch"));
  run.extra_summary = Json::object();
  run.extra_summary["config"] = read_text_file(run.dir.config());
  if (command.load_demos()) {
    DemoLoadOptions dl;
    dl.one_id_per_episode = o.demo_per_episode;
    run.demos = Demonstrations::load(o.demos, envs::env_spec(loop.env_id), dl);
    Json files = Json::array();
    for (const auto& d : run.demos.demonstrators()) files.push_back(d.path);
    Json dj = Json::object();
    dj["files"] = files;
    dj["demonstrators"] = run.demos.num_demonstrators();
    dj["rows"] = run.demos.rows();
    run.extra_summary["demonstrations"] = dj;
    if (loop.progress)
      std::cerr << fmt::format("{}: {} demonstrators, {} rows from {} input(s)\n", o.method,
                               run.demos.num_demonstrators(), run.demos.rows(), o.demos.size());
  }
  const TrainSummary sum = command.build(run);
  std::cout << fmt::format(
      "{} seed {}: final score {:.2f} (mean of the last {} evaluations{}), "
      "{} steps in {:.1f} s; run directory {}\n",
      command.label(), loop.seed, sum.final_score,
      std::min<size_t>(sum.evals.size(), static_cast<size_t>(loop.final_window)),
      command.note ? command.note() : "", sum.steps, sum.wall_s, o.out);
  std::cout << format_time_breakdown(sum.time, sum.wall_s, sum.time_off_thread);
}

}  // namespace

void add_run_command(CLI::App& app, const std::string& name, const std::string& about,
                     RunOptions& o, RunConfig& loop, RunCommand command) {
  VILD_CHECK(command.add_options && command.load_demos && command.build && command.label,
             "add_run_command '", name, "': add_options, load_demos, build and label are required");
  CLI::App* cmd = app.add_subcommand(name, about);
  command.add_options(*cmd);
  apply_strict_values(*cmd);  // integer ranges in plain numbers (tools/cli/strict_values.h)
  cmd->callback([cmd, &o, &loop, command] { run_command(*cmd, o, loop, command); });
}

}  // namespace vild::cli
