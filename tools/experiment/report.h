// tools/experiment/report.h: `vild experiment report DIR`: aggregates an experiment's runs the way
// the paper does (reference_spec 2.6): final score per seed = mean of the last W evaluations
// (W = the spec's final_window, 100 in the paper), then mean and standard error over seeds, and a
// two-sample t-test against the best method of each task (bold when p > 0.01). Writes
// <report>/results.md, results.csv, curves.csv, covariance.csv, contexts.csv, meta.json, and
// draws the figures with tools/plot/report_plots.py (python3 + matplotlib) into <report>/figures/.
// With the authors' curves (ReportOptions::reference_dir) every cell gets their final score beside
// ours (results.md "Against the authors' runs", results.csv ref_*), and reference_curves.csv their
// mean curve, which the figures draw dashed under ours.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tools/experiment/learning_speed.h"
#include "tools/experiment/spec.h"

namespace vild::experiment {

struct ReportOptions {
  std::string dir;                  // the experiment directory: spec.json and runs/ (or the runs' task folders)
  std::string out;                  // empty: <dir>/report
  bool include_unfinished = false;  // score runs without summary.json too (their last W evaluations)
  bool plots = true;
  std::string python;               // empty: $VILD_PYTHON, python3 on PATH, /usr/bin/python3
  std::string plot_script;          // empty: tools/plot/report_plots.py next to the program
  double significance = 0.01;       // bold when p > this
  // the authors' training curves (tools/experiment/reference.h) set beside each cell; empty: none
  std::string reference_dir;
  // learning speed against the authors' runs (tools/experiment/learning_speed.h): evaluations
  // per window
  std::size_t speed_window = 10;
};

struct MethodResult {
  std::string task, method, task_name, method_name;
  int n_runs = 0;                   // runs in the spec
  std::vector<double> scores;       // per scored seed
  std::vector<uint64_t> seeds;
  std::vector<Curve> curves;        // per scored seed: step, eval_return_mean
  double mean = 0, se = 0;
  double p_vs_best = 0;             // NaN when untestable
  bool best = false, bold = false;
  // InfoGAIL: per seed the context with the highest last-W average (reference_spec 2.6)
  std::vector<double> best_context_scores;
  double best_context_mean = 0, best_context_se = 0;
  // the authors' runs of the same cell (ReportOptions::reference_dir): their final scores, mean
  // and s.e. over their seeds, and (mean - ref_mean) / sqrt(se^2 + ref_se^2) (se 0 for one seed)
  std::string ref_where;  // which of their runs (a glob pattern under the folder); empty: none
  std::vector<double> ref_scores;
  std::vector<uint64_t> ref_seeds;
  std::vector<std::pair<std::vector<double>, std::vector<double>>> ref_curves;  // step, r_avg
  std::vector<std::vector<double>> ref_final_cov;  // VILD: their final C(k) per run
  double ref_mean = 0, ref_se = 0, diff_in_se = 0;
  LearningSpeed speed;  // ours against theirs (NaN level without their runs)
};

struct Report {
  std::vector<MethodResult> results;  // task-major, in spec order
  std::string markdown;
};

/// computes the report (no files written)
Report compute_report(const ExperimentSpec& spec, const std::string& dir, const ReportOptions& o);
/// writes every file and the figures; returns the exit code (0 also when figures were skipped)
int write_report(const ReportOptions& o);

}  // namespace vild::experiment
