#include "tools/experiment/report.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "tools/experiment/reference.h"
#include "tools/experiment/run_files.h"
#include "vild/error.h"
#include "vild/run_dir.h"
#include "vild/share_dir.h"
#include "vild/stats.h"

namespace fs = std::filesystem;

namespace vild::experiment {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double x) {  // CSV numbers: full precision, empty for NaN
  if (!std::isfinite(x)) return "";
  return fmt::format("{}", x);  // the shortest text that reads back exactly
}

std::string speed_num(double x) { return std::isinf(x) ? std::string("inf") : num(x); }

std::string score_text(double x) {  // table cells: integers for large values as the paper's table
  if (!std::isfinite(x)) return "–";
  if (std::fabs(x) >= 100) return fmt::format("{:.0f}", x);
  if (std::fabs(x) >= 1) return fmt::format("{:.1f}", x);
  return fmt::format("{:.3f}", x);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// the folder holding <task>/<method>/seed<S>: <dir>/runs/ as `vild experiment run` writes it, or
// <dir>/ as the repository's results/<spec>/ keep them (no runs/ folder)
std::string runs_root(const std::string& dir) {
  return fs::is_directory(dir + "/runs") ? dir + "/runs/" : dir + "/";
}

std::string run_dir_of(const std::string& root, const std::string& task, const std::string& method,
                       uint64_t seed) {
  return root + task + "/" + method + "/seed" + std::to_string(seed);
}

bool scored(const std::string& run, const ReportOptions& o) {
  const RunState s = run_state(run);
  return s == RunState::kFinished || (o.include_unfinished && file_exists(RunDir{run}.progress_csv()));
}

std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

// one curve per seed -> (step, n, mean, se) with the seeds that logged that step
struct CurvePoint {
  double step;
  int n;
  double mean, se;
};
std::vector<CurvePoint> aggregate_curves(const std::vector<std::pair<std::vector<double>, std::vector<double>>>& curves) {
  std::map<double, std::vector<double>> by_step;
  for (const auto& [steps, values] : curves)
    for (size_t i = 0; i < steps.size(); ++i)
      if (std::isfinite(steps[i]) && std::isfinite(values[i])) by_step[steps[i]].push_back(values[i]);
  std::vector<CurvePoint> out;
  for (const auto& [step, vals] : by_step)
    out.push_back({step, static_cast<int>(vals.size()), mean(vals), standard_error(vals, 0)});
  return out;
}

Json json_or_null(const Json& j, const std::string& key) { return j.contains(key) ? j.at(key) : Json(); }

std::vector<double> numbers_of(const Json& j) {
  std::vector<double> out;
  if (!j.is_array()) return out;
  for (const auto& x : j) out.push_back(x.is_number() ? x.get<double>() : kNaN);
  return out;
}

}  // namespace

Report compute_report(const ExperimentSpec& spec, const std::string& dir, const ReportOptions& o) {
  Report rep;
  const size_t w = static_cast<size_t>(spec.final_window);
  const std::vector<RunSpec> all_runs = expand_runs(spec, dir);
  const std::string root = runs_root(dir);
  for (const auto& t : spec.tasks) {
    const size_t first = rep.results.size();
    for (const auto& m : spec.methods) {
      MethodResult r;
      r.task = t.id;
      r.method = m.id;
      r.task_name = t.name;
      r.method_name = m.name;
      r.n_runs = static_cast<int>(spec.seeds.size());
      for (uint64_t seed : spec.seeds) {
        const std::string run = run_dir_of(root, t.id, m.id, seed);
        if (!scored(run, o)) continue;
        const Csv csv = read_csv(RunDir{run}.progress_csv());
        const auto curve = finite(csv.column("eval_return_mean"));
        if (curve.empty()) continue;
        r.scores.push_back(mean_of_last(curve, w));
        r.seeds.push_back(seed);
        r.curves.emplace_back(csv.column("step"), csv.column("eval_return_mean"));
        const auto ctx = csv.numbered_columns("ctx_return_c");
        if (!ctx.empty()) {
          double best = -std::numeric_limits<double>::infinity();
          for (const auto& c : ctx) {
            const auto v = finite(csv.column(c));
            if (!v.empty()) best = std::max(best, mean_of_last(v, w));
          }
          r.best_context_scores.push_back(best);
        }
      }
      r.mean = mean(r.scores);
      r.se = standard_error(r.scores, 0);
      r.best_context_mean = mean(r.best_context_scores);
      r.best_context_se = standard_error(r.best_context_scores, 0);
      r.ref_mean = r.ref_se = r.diff_in_se = kNaN;
      ReferenceKey key;
      const auto run = std::find_if(all_runs.begin(), all_runs.end(),
                                    [&](const RunSpec& s) { return s.task == t.id && s.method == m.id; });
      if (!o.reference_dir.empty() && run != all_runs.end() && reference_key(run->start_args, &key)) {
        const ReferenceCell cell = load_reference(o.reference_dir, t.env, t.noise, key, spec.final_window);
        r.ref_where = cell.where;
        for (const auto& rr : cell.runs) {
          r.ref_scores.push_back(rr.score);
          r.ref_seeds.push_back(rr.seed);
          r.ref_curves.emplace_back(rr.steps, rr.returns);
          if (!rr.final_cov.empty()) r.ref_final_cov.push_back(rr.final_cov);
        }
        r.ref_mean = cell.mean;
        r.ref_se = cell.se;
        if (!r.scores.empty() && !r.ref_scores.empty()) {
          const double se_ours = r.scores.size() < 2 ? 0.0 : r.se;
          const double combined = std::sqrt(se_ours * se_ours + r.ref_se * r.ref_se);
          r.diff_in_se = combined > 0 ? (r.mean - r.ref_mean) / combined : kNaN;
        }
      }
      r.speed = learning_speed(r.curves, r.ref_curves, r.ref_mean, o.speed_window);
      rep.results.push_back(std::move(r));
    }
    // the best method of the task, and a two-sample t-test of every other method against it
    int best = -1;
    for (size_t i = first; i < rep.results.size(); ++i)
      if (!rep.results[i].scores.empty() && (best < 0 || rep.results[i].mean > rep.results[best].mean))
        best = static_cast<int>(i);
    for (size_t i = first; i < rep.results.size(); ++i) {
      auto& r = rep.results[i];
      r.p_vs_best = kNaN;
      if (best < 0 || r.scores.empty()) continue;
      r.best = static_cast<int>(i) == best;
      if (r.best) {
        r.p_vs_best = 1.0;
        r.bold = true;
        continue;
      }
      r.p_vs_best = student_t_test(r.scores, rep.results[best].scores).p;
      r.bold = std::isfinite(r.p_vs_best) && r.p_vs_best > o.significance;
    }
  }

  // the Markdown table in the paper's format (reference_spec 9): tasks as rows, methods as columns
  std::ostringstream md;
  int finished = 0, total = 0;
  for (const auto& t : spec.tasks)
    for (const auto& m : spec.methods)
      for (uint64_t seed : spec.seeds) {
        ++total;
        finished += run_state(run_dir_of(root, t.id, m.id, seed)) == RunState::kFinished;
      }
  md << "# Experiment " << spec.name << "\n\n";
  if (!spec.description.empty()) md << spec.description << "\n\n";
  if (!spec.figure.empty()) md << "Reproduces: " << spec.figure << "\n\n";
  md << fmt::format(
      "Final score: per seed the mean of the last {} evaluations (progress.csv eval_return_mean), then "
      "mean ± standard error over seeds (population std / sqrt(n), as np.std). **Bold**: the best method of "
      "the row and every method a two-sample t-test (Student, pooled variance, two-sided) cannot tell "
      "from it at p > {}. Runs finished: {} of {}{}.\n\n",
      spec.final_window, o.significance, finished, total,
      o.include_unfinished ? " (unfinished runs scored on their evaluations so far)" : "");
  std::vector<std::string> columns;
  std::map<std::string, bool> has_ctx;
  for (const auto& m : spec.methods) {
    for (const auto& r : rep.results)
      if (r.method == m.id && !r.best_context_scores.empty()) has_ctx[m.id] = true;
    // InfoGAIL-like methods: "mean / best context" in one cell, as the paper's table
    columns.push_back(has_ctx[m.id] ? m.name + " mean / best context" : m.name);
  }
  md << "| task / data |";
  for (const auto& c : columns) md << " " << c << " |";
  md << "\n|---|";
  for (size_t i = 0; i < columns.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& t : spec.tasks) {
    md << "| " << t.name << " |";
    for (const auto& m : spec.methods) {
      for (const auto& r : rep.results) {
        if (r.task != t.id || r.method != m.id) continue;
        // one seed has no standard error: the mean alone
        std::string cell = r.scores.empty() ? "–"
                           : r.scores.size() < 2 ? score_text(r.mean)
                                                 : score_text(r.mean) + " ± " + score_text(r.se);
        if (!r.scores.empty() && static_cast<int>(r.scores.size()) < r.n_runs)
          cell += fmt::format(" ({}/{} seeds)", r.scores.size(), r.n_runs);
        if (r.bold) cell = "**" + cell + "**";
        if (has_ctx[m.id])
          cell += " / " + (r.best_context_scores.empty() ? std::string("–")
                                                         : score_text(r.best_context_mean) + " ± " +
                                                               score_text(r.best_context_se));
        md << " " << cell << " |";
      }
    }
    md << "\n";
  }
  md << "\n## Per method\n\n| task | method | seeds scored | final score | s.e. | p vs best | per-seed scores |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const auto& r : rep.results) {
    std::string per_seed;
    for (size_t i = 0; i < r.scores.size(); ++i)
      per_seed += fmt::format("{}s{}: {}", i ? ", " : "", r.seeds[i], score_text(r.scores[i]));
    md << fmt::format("| {} | {} | {}/{} | {} | {} | {} | {} |\n", r.task_name, r.method_name, r.scores.size(),
                      r.n_runs, score_text(r.mean), r.scores.size() < 2 ? "–" : score_text(r.se),
                      r.best ? "best" : (std::isfinite(r.p_vs_best) ? fmt::format("{:.3g}", r.p_vs_best) : "–"),
                      per_seed.empty() ? "–" : per_seed);
  }
  bool any_ref = false;
  for (const auto& r : rep.results) any_ref = any_ref || !r.ref_scores.empty();
  if (any_ref) {
    md << fmt::format(
        "\n## Against the authors' runs\n\nThe authors' final scores from their own training curves ({}), "
        "scored the same way (mean of r_avg over their last {} rows, then mean ± s.e. over their seeds). "
        "Δ / s.e. = (ours − theirs) / sqrt(s.e. ours² + s.e. theirs²), with s.e. 0 for a single seed of ours; "
        "*below band*: ours under their mean − 2 s.e.\n\n"
        "| task | method | ours | seeds | authors' | their seeds | Δ | Δ / s.e. | |\n|---|---|---|---|---|---|---|---|---|\n",
        o.reference_dir, spec.final_window);
    for (const auto& r : rep.results) {
      if (r.ref_scores.empty()) continue;
      const bool have = !r.scores.empty();
      const bool below = have && r.mean < r.ref_mean - 2 * r.ref_se;
      md << fmt::format("| {} | {} | {} | {} | {} ± {} | {} | {} | {} | {} |\n", r.task_name, r.method_name,
                        have ? score_text(r.mean) + (r.scores.size() < 2 ? "" : " ± " + score_text(r.se)) : "–",
                        r.scores.size(), score_text(r.ref_mean), score_text(r.ref_se), r.ref_scores.size(),
                        have ? score_text(r.mean - r.ref_mean) : "–",
                        std::isfinite(r.diff_in_se) ? fmt::format("{:+.1f}", r.diff_in_se) : "–",
                        below ? "*below band*" : "");
    }
  }
  bool any_speed = false;
  for (const auto& r : rep.results) any_speed = any_speed || (!r.scores.empty() && std::isfinite(r.speed.level));
  if (any_speed) {
    md << fmt::format(
        "\n## Learning speed against the authors' runs\n\nSteps to half-way: the first step at which the mean "
        "of {} consecutive evaluations reaches half-way from the authors' start (the mean of their first {} "
        "evaluations, over their runs) to their final score; *never*: not within the run. p: two-sided "
        "Mann-Whitney U test of our steps against theirs (exact up to 60 runs; runs that never get there rank "
        "last, tied). A final score below the band beside a small p with our median later than theirs: ours learned "
        "late; beside a large p: ours learned as fast and ended lower.\n\n"
        "| task | method | start → half-way | ours, per seed | median | authors', per seed | median | p |\n"
        "|---|---|---|---|---|---|---|---|\n",
        o.speed_window, o.speed_window);
    const auto per_seed = [](const std::vector<uint64_t>& seeds, const std::vector<double>& steps) {
      std::string out;
      for (size_t i = 0; i < steps.size(); ++i)
        out += fmt::format("{}s{}: {}", i ? ", " : "", seeds[i], steps_text(steps[i]));
      return out;
    };
    for (const auto& r : rep.results) {
      if (r.scores.empty() || !std::isfinite(r.speed.level)) continue;
      md << fmt::format("| {} | {} | {} → {} | {} | {} | {} | {} | {} |\n", r.task_name, r.method_name,
                        score_text(r.speed.start), score_text(r.speed.level), per_seed(r.seeds, r.speed.ours),
                        steps_text(r.speed.ours_median), per_seed(r.ref_seeds, r.speed.theirs),
                        steps_text(r.speed.theirs_median),
                        std::isfinite(r.speed.p) ? fmt::format("{:.3g}", r.speed.p) : "–");
    }
  }
  rep.markdown = md.str();
  return rep;
}

int write_report(const ReportOptions& o) {
  VILD_CHECK(file_exists(o.dir + "/spec.json"), "'", o.dir, "' has no spec.json: give the --out directory of "
             "`vild experiment run`");
  const ExperimentSpec spec = parse_spec(read_json_file(o.dir + "/spec.json"), SpecContext{"-", o.dir, o.dir});
  const std::string out = o.out.empty() ? o.dir + "/report" : o.out;
  const std::string root = runs_root(o.dir);
  make_dirs(out);
  Report rep = compute_report(spec, o.dir, o);

  // results.csv: one row per task x method
  std::string csv = "task,task_name,method,method_name,seeds_scored,seeds_total,final_mean,final_se,p_vs_best,"
                    "best,bold,best_context_mean,best_context_se,seeds,scores,ref_n,ref_mean,ref_se,diff_in_se,"
                    "ref_seeds,ref_scores,ref_source,speed_start,speed_level,steps_to_level,ref_steps_to_level,"
                    "speed_p\n";
  for (const auto& r : rep.results) {
    std::string seeds, scores, ref_seeds, ref_scores;
    for (size_t i = 0; i < r.scores.size(); ++i) {
      seeds += (i ? ";" : "") + std::to_string(r.seeds[i]);
      scores += (i ? ";" : "") + num(r.scores[i]);
    }
    for (size_t i = 0; i < r.ref_scores.size(); ++i) {
      ref_seeds += (i ? ";" : "") + std::to_string(r.ref_seeds[i]);
      ref_scores += (i ? ";" : "") + num(r.ref_scores[i]);
    }
    std::string steps, ref_steps;  // steps to the half-way level; inf: never
    for (size_t i = 0; i < r.speed.ours.size(); ++i) steps += (i ? ";" : "") + speed_num(r.speed.ours[i]);
    for (size_t i = 0; i < r.speed.theirs.size(); ++i)
      ref_steps += (i ? ";" : "") + speed_num(r.speed.theirs[i]);
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                       csv_field(r.task),
                       csv_field(r.task_name), csv_field(r.method), csv_field(r.method_name), r.scores.size(),
                       r.n_runs, num(r.mean), num(r.se), num(r.p_vs_best), r.best ? 1 : 0, r.bold ? 1 : 0,
                       num(r.best_context_mean), num(r.best_context_se), seeds, scores, r.ref_scores.size(),
                       num(r.ref_mean), num(r.ref_se), num(r.diff_in_se), ref_seeds, ref_scores,
                       csv_field(r.ref_where), num(r.speed.start), num(r.speed.level), steps, ref_steps,
                       num(r.speed.p));
  }
  atomic_write_file(out + "/results.csv", csv);

  // curves.csv, contexts.csv, covariance.csv (every run with a progress.csv, finished or not)
  std::string curves = "task,method,step,n,mean,se\n", contexts = "task,method,context,step,n,mean,se\n";
  std::string cov =
      "task,method,k,level,cov_true,n,estimate_mean,estimate_se,spearman_mean,spearman_n,ref_n,ref_estimate_mean,"
      "ref_estimate_se\n";
  std::string cov_md;
  for (const auto& t : spec.tasks) {
    for (const auto& m : spec.methods) {
      std::vector<std::pair<std::vector<double>, std::vector<double>>> runs;
      std::map<std::string, std::vector<std::pair<std::vector<double>, std::vector<double>>>> ctx_runs;
      std::vector<std::vector<double>> estimates;
      std::vector<double> truth = t.cov_true, rhos;
      for (uint64_t seed : spec.seeds) {
        const std::string run = run_dir_of(root, t.id, m.id, seed);
        const Csv c = read_csv(RunDir{run}.progress_csv());
        if (c.rows.empty()) continue;
        runs.emplace_back(c.column("step"), c.column("eval_return_mean"));
        for (const auto& name : c.numbered_columns("ctx_return_c"))
          ctx_runs[name.substr(12)].emplace_back(c.column("step"), c.column(name));
        const auto cov_cols = c.numbered_columns("cov_k");
        if (cov_cols.empty() || !scored(run, o)) continue;
        std::vector<double> est;
        Json summary;
        if (file_exists(RunDir{run}.summary_json())) summary = read_json_file(RunDir{run}.summary_json());
        if (summary.is_object() && summary.contains("cov_estimate")) {
          est = numbers_of(summary.at("cov_estimate"));
        } else {
          for (const auto& name : cov_cols) est.push_back(c.rows.back()[c.col(name)]);
        }
        if (summary.is_object()) {
          const auto st = numbers_of(json_or_null(summary, "cov_true"));
          if (st.size() == est.size() && std::any_of(st.begin(), st.end(), [](double x) { return std::isfinite(x); }))
            truth = st;
        }
        if (truth.size() == est.size()) {
          const double rho = spearman(est, truth);
          if (std::isfinite(rho)) rhos.push_back(rho);
        }
        estimates.push_back(est);
      }
      for (const auto& p : aggregate_curves(runs))
        curves += fmt::format("{},{},{},{},{},{}\n", t.id, m.id, num(p.step), p.n, num(p.mean), num(p.se));
      for (const auto& [ctx, cr] : ctx_runs)
        for (const auto& p : aggregate_curves(cr))
          contexts += fmt::format("{},{},{},{},{},{},{}\n", t.id, m.id, ctx, num(p.step), p.n, num(p.mean), num(p.se));
      if (estimates.empty()) continue;
      size_t k_max = 0;
      for (const auto& e : estimates) k_max = std::max(k_max, e.size());
      const double rho = mean(rhos);
      // the authors' final estimates of the same cell (their last log row), when the report has them
      std::vector<std::vector<double>> ref_cov;
      for (const auto& res : rep.results)
        if (res.task == t.id && res.method == m.id) ref_cov = res.ref_final_cov;
      const bool with_ref = !ref_cov.empty();
      cov_md += fmt::format("\n### {} — {}: Spearman rank correlation with the true covariance {} "
                            "(mean over {} seed(s))\n\n| k | noise level | true covariance | estimated C_omega(k) |{}\n"
                            "|---|---|---|---|{}\n",
                            t.name, m.name, std::isfinite(rho) ? fmt::format("{:.3f}", rho) : "–", rhos.size(),
                            with_ref ? fmt::format(" the authors' ({} seeds) |", ref_cov.size()) : "",
                            with_ref ? "---|" : "");
      for (size_t k = 0; k < k_max; ++k) {
        std::vector<double> vals;
        for (const auto& e : estimates)
          if (k < e.size() && std::isfinite(e[k])) vals.push_back(e[k]);
        const double lv = k < t.levels.size() ? t.levels[k] : kNaN;
        const double tr = k < truth.size() ? truth[k] : kNaN;
        std::vector<double> theirs;
        for (const auto& e : ref_cov)
          if (k < e.size() && std::isfinite(e[k])) theirs.push_back(e[k]);
        cov += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", t.id, m.id, k, num(lv), num(tr), vals.size(),
                           num(mean(vals)), num(standard_error(vals, 0)), num(rho), rhos.size(), theirs.size(),
                           num(mean(theirs)), num(standard_error(theirs, 0)));
        cov_md += fmt::format("| {} | {} | {} | {:.4g}{} |{}\n", k, std::isfinite(lv) ? fmt::format("{:.2f}", lv) : "–",
                              std::isfinite(tr) ? fmt::format("{:.4g}", tr) : "unknown", mean(vals),
                              vals.size() < 2 ? "" : fmt::format(" ± {:.2g}", standard_error(vals, 0)),
                              !with_ref ? ""
                              : theirs.empty()
                                  ? " – |"
                                  : fmt::format(" {:.4g}{} |", mean(theirs),
                                                theirs.size() < 2 ? "" : fmt::format(" ± {:.2g}", standard_error(theirs, 0))));
      }
    }
  }
  atomic_write_file(out + "/curves.csv", curves);
  std::string ref_curves = "task,method,step,n,mean,se\n";
  for (const auto& r : rep.results)
    for (const auto& p : aggregate_curves(r.ref_curves))
      ref_curves += fmt::format("{},{},{},{},{},{}\n", r.task, r.method, num(p.step), p.n, num(p.mean), num(p.se));
  atomic_write_file(out + "/reference_curves.csv", ref_curves);
  atomic_write_file(out + "/contexts.csv", contexts);
  atomic_write_file(out + "/covariance.csv", cov);
  if (!cov_md.empty()) rep.markdown += "\n## Covariance estimates (final, per demonstrator)\n" + cov_md;

  // meta.json for the plot script: names, the figure list, the smoothing of the paper's plots
  Json meta = Json::object();
  meta["experiment"] = spec.name;
  meta["description"] = spec.description;
  meta["final_window"] = spec.final_window;
  Json tasks = Json::array(), methods = Json::array();
  for (const auto& t : spec.tasks) tasks.push_back(Json{{"id", t.id}, {"name", t.name}, {"env", t.env}});
  for (const auto& m : spec.methods) methods.push_back(Json{{"id", m.id}, {"name", m.name}});
  meta["tasks"] = tasks;
  meta["methods"] = methods;
  meta["figures"] = Json(spec.figures.empty() ? std::vector<std::string>{"curves", "covariance", "contexts"}
                                                          : spec.figures);
  meta["smoothing"] = 10;
  atomic_write_file(out + "/meta.json", dump_json(meta, 2) + "\n");

  // figures
  std::string figures_note;
  if (o.plots) {
    std::string script = o.plot_script;
    if (script.empty()) {
      std::vector<std::string> cands;
      if (const char* e = std::getenv("VILD_PLOT_SCRIPT"); e && *e) cands.push_back(e);
      std::error_code ec;
      const auto exe = fs::read_symlink("/proc/self/exe", ec);
      if (!ec) cands.push_back((exe.parent_path() / ".." / "tools" / "plot" / "report_plots.py").string());
      cands.push_back("tools/plot/report_plots.py");
      if (const std::string shared = share_dir(); !shared.empty())  // installed: share/vild/tools/plot
        cands.push_back(shared + "/tools/plot/report_plots.py");
      for (const auto& c : cands)
        if (fs::exists(c)) {
          script = fs::weakly_canonical(c).string();
          break;
        }
    }
    std::vector<std::string> pythons;
    if (!o.python.empty()) pythons.push_back(o.python);
    if (const char* e = std::getenv("VILD_PYTHON"); e && *e) pythons.push_back(e);
    pythons.push_back("python3");
    pythons.push_back("/usr/bin/python3");
    std::string python;
    for (const auto& p : pythons)
      if (std::system(("'" + p + "' -c 'import matplotlib' >/dev/null 2>&1").c_str()) == 0) {
        python = p;
        break;
      }
    if (script.empty()) {
      figures_note = "figures skipped: tools/plot/report_plots.py not found (pass --plot-script)";
    } else if (python.empty()) {
      figures_note = "figures skipped: no python3 with matplotlib found (tools/install-deps.sh installs "
                     "python3-matplotlib; or pass --python PATH)";
    } else {
      const std::string cmd = "'" + python + "' '" + script + "' '" + out + "'";
      const int rc = std::system(cmd.c_str());
      figures_note = rc == 0 ? "figures: " + out + "/figures/ (PNG and SVG)"
                             : fmt::format("figures FAILED: `{}` exited with {}", cmd, rc);
    }
  } else {
    figures_note = "figures skipped (--no-plots)";
  }
  if (fs::exists(out + "/figures")) {
    std::vector<std::string> figs;
    for (const auto& e : fs::directory_iterator(out + "/figures"))
      if (e.path().extension() == ".png") figs.push_back(e.path().filename().string());
    std::sort(figs.begin(), figs.end());
    if (!figs.empty()) {
      rep.markdown += "\n## Figures\n\n";
      for (const auto& f : figs) rep.markdown += "![" + f + "](figures/" + f + ")\n";
    }
  }
  atomic_write_file(out + "/results.md", rep.markdown);
  std::cout << rep.markdown << "\n"
            << "report: " << out
            << "/results.md, results.csv, curves.csv, reference_curves.csv, covariance.csv, contexts.csv\n"
            << figures_note << "\n";
  return 0;
}

}  // namespace vild::experiment
