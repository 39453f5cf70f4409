// `vild experiment run|run-one|report|status|plan`: experiments as files (tools/experiments/*.json)
#include <cstdio>
#include <filesystem>
#include <thread>

#include <CLI/CLI.hpp>

#include "tools/cli/cli.h"
#include "tools/experiment/cluster.h"
#include "tools/experiment/plan.h"
#include "tools/experiment/reference.h"
#include "tools/experiment/report.h"
#include "tools/experiment/runner.h"
#include "tools/experiment/spec.h"
#include "vild/error.h"

namespace vild::cli {

namespace {

// `--only failed`: the runs that failed or were stopped (as `vild experiment status` shows them), by exact id
void resolve_only_failed(const experiment::ExperimentSpec& spec, experiment::RunnerOptions& o) {
  std::string rest;
  bool failed = false;
  size_t start = 0;
  while (start <= o.only.size()) {
    const size_t end = std::min(o.only.find(',', start), o.only.size());
    const std::string part = o.only.substr(start, end - start);
    if (part == "failed") failed = true;
    else if (!part.empty()) rest += (rest.empty() ? "" : ",") + part;
    start = end + 1;
  }
  if (!failed) return;
  o.only = rest;
  o.only_ids = experiment::failed_run_ids(spec, o.out_dir);
  o.only_ids_set = true;
  std::fprintf(stderr, "vild: --only failed: %zu run(s) failed or were stopped\n", o.only_ids.size());
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto* exp = app.add_subcommand("experiment", "Experiments as files: run a spec's runs, report tables and figures");
  exp->require_subcommand(1);

  auto* run = exp->add_subcommand("run", "Run every task x method x seed of a spec as separate processes "
                                         "(skips finished runs, resumes interrupted ones)");
  struct RunArgs {
    std::string spec, data;
    experiment::RunnerOptions o;
    bool plain = false;
    std::string backend = "local";
    experiment::SlurmOptions slurm;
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
                                      "$VILD_DATA, else datasets/vild/TRAJ_h5 in $VILD_SHARED_DIR or the shared folder "
                                      "found when vild was configured)");
  run->add_option("--only", ra->o.only, "Run only the runs whose id (task/method/seedS) contains one of these comma-separated strings (e.g. normal/vild_is/,normal/gail/seed1); `failed`: the runs that failed or were stopped (see `vild experiment status`)");
  run->add_option("--backend", ra->backend, "local: this machine, --jobs at a time; slurm: a job array submitted with "
                                            "sbatch (one task per run); mpi: under `mpirun -n R`, each rank runs its share")
      ->check(CLI::IsMember({"local", "slurm", "mpi"}))
      ->capture_default_str();
  run->add_option("--partition", ra->slurm.partition, "slurm: the partition (sbatch --partition)");
  run->add_option("--cpus-per-run", ra->slurm.cpus_per_run, "slurm: cores per array task (--cpus-per-task); 2+ also sets the runs' --threads")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  run->add_option("--time-limit", ra->slurm.time_limit, "slurm: time limit per run (sbatch --time, e.g. 04:00:00); "
                                                        "a task that hits it resumes from its checkpoint when resubmitted");
  run->add_option("--max-parallel", ra->slurm.max_parallel, "slurm: array tasks at a time (--array=...%M; 0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run->add_option("--sbatch-arg", ra->slurm.sbatch_args, "slurm: an extra sbatch argument (repeatable, e.g. --sbatch-arg=--account=abc)")
      ->allow_extra_args(false);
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
    resolve_only_failed(spec, ra->o);
    if (ra->backend == "slurm") {
      ra->slurm.spec_path = std::filesystem::absolute(path).string();
      ra->slurm.data_dir = ra->data.empty() ? "" : std::filesystem::absolute(ra->data).string();
      if (ra->slurm.cpus_per_run > 1 && ra->o.threads_per_run == 0) ra->o.threads_per_run = ra->slurm.cpus_per_run;
      const int rc = experiment::submit_slurm(spec, ra->o, ra->slurm);
      if (rc != 0) throw CLI::RuntimeError(rc);
      return;
    }
    if (ra->backend == "mpi") {
      const int rc = experiment::run_mpi(spec, path, ra->o);
      if (rc != 0) throw CLI::RuntimeError("this rank's runs are incomplete (see above); rerun the same mpirun to continue", rc);
      return;
    }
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
  rep->add_option("--speed-window", ro->speed_window,
                  "Learning speed against the authors' runs: evaluations averaged per window")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  auto ref = std::make_shared<std::string>();
  auto no_ref = std::make_shared<bool>(false);
  rep->add_option("--reference", *ref,
                  "The authors' training curves (reference_results: <METHOD>/<env>/*.csv.gz) set beside "
                  "each cell (default: $VILD_REFERENCE, else reference_results in $VILD_SHARED_DIR or "
                  "the shared folder found when vild was configured)");
  rep->add_flag("--no-reference", *no_ref, "Leave the authors' curves out");
  rep->callback([ro, ref, no_ref] {
    ro->reference_dir = *no_ref ? "" : !ref->empty() ? *ref : experiment::default_reference_dir();
    VILD_CHECK(*no_ref || ref->empty() || std::filesystem::is_directory(*ref), "--reference '", *ref,
               "' is not a directory (the reference_results folder, or --no-reference)");
    experiment::write_report(*ro);
  });

  auto* one = exp->add_subcommand("run-one", "Run the I-th run of a spec (the index `run --dry-run` prints): "
                                              "what a SLURM array task runs; skips, resumes and locks as `run`");
  struct OneArgs {
    std::string spec, data;
    experiment::RunOneOptions o;
  };
  auto oa = std::make_shared<OneArgs>();
  one->add_option("spec", oa->spec, "Spec file, or a name in tools/experiments/")->required();
  one->add_option("--out", oa->o.out_dir, "Experiment directory")->required();
  one->add_option("--index", oa->o.index, "The run's index in the spec (0-based; `run --dry-run` lists them)")
      ->required()
      ->check(CLI::NonNegativeNumber);
  one->add_option("--data", oa->data, "Directory of the demonstration data, ${data} in specs");
  one->add_option("--threads-per-run", oa->o.threads_per_run, "Env threads of the run, replacing the spec's --threads when 2+")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  one->add_option("--vild", oa->o.vild_path, "The vild program the run uses (default: this one)");
  one->callback([oa] {
    std::string path;
    const auto spec = experiment::load_spec(oa->spec, {oa->data, oa->o.out_dir, ""}, &path);
    const int rc = experiment::run_one(spec, path, oa->o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });

  auto* st = exp->add_subcommand("status", "Which runs of an experiment directory are done, running, queued, failed "
                                           "(run directories, the local runner, squeue/sacct)");
  auto sd = std::make_shared<std::pair<std::string, std::string>>();
  st->add_option("dir", sd->first, "Experiment directory")->required();
  st->add_option("--data", sd->second, "Directory of the demonstration data (as given to `run`)");
  st->callback([sd] { experiment::print_status(sd->first, sd->second); });

  auto* pl = exp->add_subcommand("plan", "Expected wall time of a spec on C cores (or N nodes x C cores): measured "
                                         "costs, longest-first scheduling, the critical path");
  struct PlanArgs {
    std::vector<std::string> specs;
    std::string data;
    experiment::PlanOptions o;
  };
  auto pa = std::make_shared<PlanArgs>();
  pl->add_option("spec", pa->specs, "Spec file(s), or names in tools/experiments/; several are planned as one "
                                     "schedule (--out DIR then holds one directory per spec, DIR/<name>)")->required();
  auto* cores = pl->add_option("--cores", pa->o.cores, "Cores (one run per core)")->check(CLI::PositiveNumber);
  auto* nodes = pl->add_option("--nodes", pa->o.nodes, "Nodes")->check(CLI::PositiveNumber);
  auto* cpn = pl->add_option("--cores-per-node", pa->o.cores_per_node, "Cores per node")->check(CLI::PositiveNumber);
  cores->excludes(nodes)->excludes(cpn);
  nodes->needs(cpn);
  cpn->needs(nodes);
  pl->add_option("--out", pa->o.out_dir, "Experiment directory whose finished and running runs give measured costs");
  pl->add_option("--data", pa->data, "Directory of the demonstration data");
  pl->add_option("--only", pa->o.only,
                 "Plan only the runs whose id (task/method/seedS) contains one of these comma-separated strings, "
                 "as `run --only` selects (the costs still come from every measured run)");
  pl->add_flag("--check", pa->o.check,
              "Check the cost model on --out DIR: every finished run planned as if it had not run (from the "
              "other runs), next to the wall time it took (--cores optional: the schedule of those runs)");
  pl->callback([pa] {
    std::vector<experiment::ExperimentSpec> specs;
    for (const auto& name : pa->specs) specs.push_back(experiment::load_spec(name, {pa->data, pa->o.out_dir, ""}));
    experiment::print_plan(specs, pa->o);
  });
}


}  // namespace vild::cli
