// tools/experiment/plan.h: `vild experiment plan SPEC`: the expected wall time of a spec on C cores
// (or N nodes x C cores) from each run's measured seconds per step (DIR's finished and running
// runs), else a documented default cost table (docs/experiments.md "Planning"), scheduled longest
// first; `--check` tests the cost model on DIR's finished runs. The MPI backend uses the same
// costs and schedule.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "tools/experiment/spec.h"

namespace vild::experiment {

struct PlannedRun {
  RunSpec run;
  int index = 0;
  double rate = 0;         // seconds per step
  std::string source;      // "measured", "task x method", "default (<trainer>)"
  double total_s = 0;      // the whole run
  double remaining_s = 0;  // what is left of it in DIR (0 when finished)
  bool finished = false;   // its summary.json in DIR says so (and it was not hidden)
};

/// seconds per step of every run: its own measured rate in out_dir (finished: wall_s / steps;
/// running or interrupted: its wall time so far plus the rest at the recent rate of
/// progress.csv), else the mean of its task x method's measured runs, else the task's measured
/// runs with the same trainer, else default_rate(). Runs whose ids are in `hide` are costed as if
/// nothing of them were measured (`plan --check`: each finished run predicted from the others).
std::vector<PlannedRun> estimate_costs(const ExperimentSpec& spec, const std::string& out_dir,
                                       const std::set<std::string>& hide = {});

/// the cost table: seconds per env (or gradient) step of one run on one core, by trainer
double default_rate(const RunSpec& run, std::string* trainer = nullptr);

struct Schedule {
  std::vector<std::vector<int>> slots;  // per slot (core / rank): positions in the input, in order
  std::vector<double> load_s;           // per slot
  double makespan_s = 0;
  int critical_slot = 0;
};

/// longest-first list scheduling (LPT): each job, longest first, goes to the least loaded slot
/// (ties: the lowest slot); deterministic
Schedule schedule_longest_first(const std::vector<double>& durations, int slots);

struct PlanOptions {
  int cores = 0, nodes = 0, cores_per_node = 0;
  std::string out_dir;  // measured costs and what is left (optional)
  std::string only;     // plan only the runs `vild experiment run --only` would select
  bool check = false;   // instead: each finished run of out_dir planned from the others vs measured
};
/// prints the plan of one spec, or of several as one schedule (--out DIR: DIR/<spec name> each)
int print_plan(const std::vector<ExperimentSpec>& specs, const PlanOptions& o);

}  // namespace vild::experiment
