// `vild experiment run|report|status`: experiments as files (tools/experiments/*.json)
#include <thread>

#include <CLI/CLI.hpp>

#include "tools/cli/cli.h"
#include "tools/experiment/report.h"
#include "tools/experiment/runner.h"
#include "tools/experiment/spec.h"

namespace vild::cli {

void add_experiment_command(CLI::App& app) {
  auto* exp = app.add_subcommand("experiment", "Experiments as files: run a spec's runs, report tables and figures");
  exp->require_subcommand(1);

  auto* run = exp->add_subcommand("run", "Run every task x method x seed of a spec as separate processes "
                                         "(skips finished runs, resumes interrupted ones)");
  struct RunArgs {
    std::string spec, data;
    experiment::RunnerOptions o;
    bool plain = false;
  };
  auto ra = std::make_shared<RunArgs>();
  ra->o.jobs = std::max(1u, std::thread::hardware_concurrency());
  run->add_option("spec", ra->spec, "Spec file, or a name in tools/experiments/ (e.g. tiny, halfcheetah)")->required();
  run->add_option("--out", ra->o.out_dir, "Experiment directory (runs/, spec.json, state.json)")->required();
  run->add_option("--jobs,-j", ra->o.jobs, "Runs at a time (each uses 1 torch thread and --threads-per-run env threads; default: the cores)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run->add_option("--threads-per-run", ra->o.threads_per_run,
                  "Env threads per run, replacing the spec's --threads (2+: evaluation on a second "
                  "thread, same results); 0 = min(2, cores / jobs)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run->add_option("--data", ra->data, "Directory of the demonstration data, ${data} in specs (default: "
                                      "$VILD_DATA, else ../shared/datasets/vild/TRAJ_h5 next to the repository)");
  run->add_option("--only", ra->o.only, "Run only the runs whose id (task/method/seedS) contains one of these comma-separated strings (e.g. normal/vild_is/,normal/gail/seed1)");
  run->add_option("--vild", ra->o.vild_path, "The vild program the runs use (default: this one)");
  run->add_flag("--dry-run", ra->o.dry_run, "Print every run, its state and its command; start nothing");
  run->add_flag("--plain", ra->plain, "Plain status lines even on a terminal");
  run->add_option("--status-every", ra->o.plain_every_s, "Seconds between plain status lines")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run->callback([ra] {
    if (ra->plain) ra->o.tty = 0;
    std::string path;
    experiment::SpecContext ctx{ra->data, ra->o.out_dir, ""};
    const auto spec = experiment::load_spec(ra->spec, ctx, &path);
    const unsigned cores = std::thread::hardware_concurrency();
    if (cores > 0 && static_cast<unsigned>(ra->o.jobs) > cores)
      std::fprintf(stderr, "vild: warning: --jobs %d > %u cores: the runs will compete for the CPU\n",
                   ra->o.jobs, cores);
    const int rc = experiment::run_experiment(spec, path, ra->o);
    if (rc != 0)
      throw CLI::RuntimeError(rc == 130 ? "experiment interrupted; rerun the same command to continue"
                                        : "experiment incomplete: some runs failed (see above)",
                              rc);
  });

  auto* rep = exp->add_subcommand("report", "Tables (Markdown, CSV) and figures (PNG, SVG) of an experiment directory");
  auto ro = std::make_shared<experiment::ReportOptions>();
  rep->add_option("dir", ro->dir, "Experiment directory of `vild experiment run`")->required();
  rep->add_option("--out", ro->out, "Report directory (default: DIR/report)");
  rep->add_flag("--include-unfinished", ro->include_unfinished,
                "Score unfinished runs too, on their evaluations so far");
  rep->add_flag("!--no-plots", ro->plots, "Tables only");
  rep->add_option("--python", ro->python, "python3 with matplotlib for the figures");
  rep->add_option("--plot-script", ro->plot_script, "The plot script (default: tools/plot/report_plots.py)");
  rep->add_option("--significance", ro->significance, "Bold when the t-test's p > this (the paper: 0.01)")
      ->capture_default_str();
  rep->callback([ro] { experiment::write_report(*ro); });

  auto* st = exp->add_subcommand("status", "Which runs of an experiment directory are done, running, queued");
  auto sd = std::make_shared<std::string>();
  st->add_option("dir", *sd, "Experiment directory")->required();
  st->callback([sd] { experiment::print_status(*sd); });
}

}  // namespace vild::cli
