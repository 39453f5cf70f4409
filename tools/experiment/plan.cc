#include "tools/experiment/plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>

#include "tools/experiment/run_files.h"
#include "tools/experiment/runner.h"
#include "vild/error.h"
#include "vild/logger.h"
#include "vild/run_dir.h"

namespace vild::experiment {

double default_rate(const RunSpec& run, std::string* trainer) {
  // seconds per step of one run on one core, evaluations included (docs/experiments.md "Planning":
  // from this project's measurements; DIR's own measurements replace them as soon as runs have
  // progress rows)
  const std::vector<std::string>& a = run.start_args;
  std::string t = a.empty() ? "train" : a[0];
  if (t == "train") t = arg_value(a, "--algo").empty() ? "trpo" : arg_value(a, "--algo");
  const std::string env = arg_value(a, "--env"), method = arg_value(a, "--method");
  if (trainer) *trainer = t + (method == "infogail" ? ", infogail" : "");
  struct Cost {
    const char* trainer;
    const char* env;     // substring of the env id; "" = any
    const char* method;  // "" = any
    double s_per_step;
  };
  // (the AVX2 2-core machine of 2026-12-18 where marked so; the others from the AVX-512 machine
  // of earlier sessions, about 1.3-2x faster)
  static const Cost kTable[] = {
      {"bc", "", "", 5e-3},  // BC family: 2.3-7.4 ms per gradient step (docs/bc.md)
      // HalfCheetah InfoGAIL, derived (2026-12-18): 10x a VILD run's evaluations (837 s of 2939 s
      // per 10M evaluation steps) plus the rest of that run
      {"trpo", "", "infogail", 2.1e-3},
      // VILD (IS) + SAC, Humanoid, derived (2026-12-18): the off-policy step 19 ms on one thread
      // (`vild bench vild`) plus env steps and evaluations, ~2 ms
      {"sac", "Humanoid", "", 2.1e-2},
      {"sac", "", "", 1.6e-3},  // Pendulum SAC: 30k steps in 45-49 s (docs/training.md)
      {"ppo", "", "", 7e-4},    // LunarLander PPO: 300k steps in 97-345 s (docs/baselines.md)
      // Walker2d VILD (IS) seed 1, 2026-12-18: 5M steps in 63 min (46% of it evaluation)
      {"trpo", "Walker2d", "", 7.6e-4},
      // HalfCheetah SDNTN VILD (IS) seeds 1-3, 2026-12-18: 5M steps in 33-49 min
      {"trpo", "", "", 5.0e-4},
  };
  for (const auto& c : kTable)
    if (t == c.trainer && env.find(c.env) != std::string::npos &&
        (!*c.method || method == c.method))
      return c.s_per_step;
  return 5.0e-4;
}

namespace {

// the share of a finished run's wall time spent by step x (linear between its progress rows), NaN
// when its progress.csv does not tell
double wall_share_at(const std::string& run_dir, double x, double total_wall_s) {
  const Csv c = read_csv(RunDir{run_dir}.progress_csv());
  const std::vector<double> step = c.column("step"), wall = c.column("wall_s");
  if (step.size() < 2 || wall.size() != step.size() || !(total_wall_s > 0)) return std::nan("");
  for (size_t i = 1; i < step.size(); ++i) {
    if (!(step[i] >= x)) continue;
    const double ds = step[i] - step[i - 1];
    const double w =
        ds > 0 ? wall[i - 1] + (wall[i] - wall[i - 1]) * (x - step[i - 1]) / ds : wall[i];
    return std::isfinite(w) && w > 0 ? w / total_wall_s : std::nan("");
  }
  return std::nan("");
}

}  // namespace

std::vector<PlannedRun> estimate_costs(const ExperimentSpec& spec, const std::string& out_dir,
                                       const std::set<std::string>& hide) {
  std::vector<PlannedRun> out;
  const std::string dir = out_dir.empty() ? "/nonexistent-vild-plan" : out_dir;
  int index = 0;
  // a running run's measured part: (step, wall_s) so far, to which its recent rate adds the rest
  std::map<int, std::pair<double, double>> so_far;
  for (auto& r : expand_runs(spec, dir)) {
    PlannedRun p;
    p.index = index++;
    p.run = r;
    double step = 0, wall = 0, recent = std::nan("");
    const bool hidden = hide.count(r.id) > 0;  // nothing of it counts: its files are not read
    const RunState s = out_dir.empty() || hidden ? RunState::kNew : run_state(r.dir);
    bool done = false;
    if (hidden) {
    } else if (s == RunState::kFinished) {
      const Json sum = read_json_or_null(RunDir{r.dir}.summary_json());
      const double w = sum.is_object() ? sum.value("wall_s", Json(0.0)).get<double>() : 0;
      const double n = sum.is_object() ? sum.value("steps", Json(0.0)).get<double>() : 0;
      if (w > 0 && n > 0) p.rate = w / n;
      done = true;
      p.finished = true;
      step = static_cast<double>(r.steps);
    } else if (!out_dir.empty() && last_progress(r.dir, &step, &wall, &recent)) {
      if (std::isfinite(recent) && recent > 0) {
        p.rate = recent;
        if (std::isfinite(wall) && wall >= 0) so_far[p.index] = {step, wall};
      } else if (step > 0 && wall > 0) {
        p.rate = wall / step;
      }
    }
    if (p.rate > 0) p.source = "measured";
    p.remaining_s = done ? 0 : std::max(0.0, static_cast<double>(r.steps) - step);  // steps for now
    out.push_back(std::move(p));
  }
  // a running run: the share of the time its task x method's finished runs had spent by its step
  // (their speed changes over a run: VILD's q_step 10 in the first quarter, episode lengths), else
  // the rest at its recent speed; its rate is then the whole run's, which the runs priced from it
  // below take (its recent rate alone can be far off, e.g. while a build shares the machine)
  std::map<int, std::pair<double, double>> running;  // index -> (total_s, remaining_s)
  for (auto& p : out) {
    const auto it = so_far.find(p.index);
    if (it == so_far.end()) continue;
    const auto [step, wall] = it->second;
    double share = 0;
    int n = 0;
    for (const auto& q : out)
      if (q.run.task == p.run.task && q.run.method == p.run.method && q.source == "measured" &&
          !so_far.count(q.index) && q.run.steps == p.run.steps && q.rate > 0) {
        const double f =
            wall_share_at(q.run.dir, step, q.rate * static_cast<double>(q.run.steps));
        if (std::isfinite(f) && f > 0 && f <= 1) {
          share += f;
          ++n;
        }
      }
    const double left = p.remaining_s * p.rate;  // (remaining_s is in steps here)
    const double total = n > 0 && wall > 0 ? wall * n / share : wall + left;
    running[p.index] = {total, std::max(0.0, total - wall)};
    p.rate = total / static_cast<double>(p.run.steps);
  }
  // the rest: the mean of their task x method's measured runs, else the default table
  std::vector<std::string> trainers(out.size());
  std::vector<double> fallbacks(out.size());
  for (size_t k = 0; k < out.size(); ++k) fallbacks[k] = default_rate(out[k].run, &trainers[k]);
  for (size_t k = 0; k < out.size(); ++k) {
    auto& p = out[k];
    if (p.rate > 0) continue;
    double sum = 0;
    int n = 0;
    for (const auto& q : out)
      if (q.source == "measured" && q.run.task == p.run.task && q.run.method == p.run.method) {
        sum += q.rate;
        ++n;
      }
    if (n > 0) {
      p.rate = sum / n;
      p.source = "task x method";
      continue;
    }
    // then the task's measured runs of other methods with the same trainer: the env stepping and
    // the evaluations (most of a run; 46% of a Walker2d VILD run is evaluation) are the task's,
    // the updates differ by method (VILD's q_psi and omega steps are 8% of that run)
    const std::string& t = trainers[k];
    for (size_t j = 0; j < out.size(); ++j) {
      const auto& q = out[j];
      if (q.source == "measured" && q.run.task == p.run.task && trainers[j] == t) {
        sum += q.rate;
        ++n;
      }
    }
    if (n > 0) {
      p.rate = sum / n;
      p.source = "task (" + t + ", other methods)";
    } else {
      p.rate = fallbacks[k];
      p.source = "default (" + t + ")";
    }
  }
  for (auto& p : out) {
    p.total_s = p.rate * static_cast<double>(p.run.steps);
    p.remaining_s *= p.rate;
  }
  for (auto& p : out) {
    const auto it = running.find(p.index);
    if (it == running.end()) continue;
    p.total_s = it->second.first;
    p.remaining_s = it->second.second;
  }
  return out;
}

Schedule schedule_longest_first(const std::vector<double>& durations, int slots) {
  VILD_CHECK(slots >= 1, "scheduling needs at least one core, got ", slots);
  Schedule s;
  s.slots.assign(static_cast<size_t>(slots), {});
  s.load_s.assign(static_cast<size_t>(slots), 0.0);
  std::vector<int> order(durations.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return durations[a] > durations[b]; });
  for (int k : order) {
    const auto it = std::min_element(s.load_s.begin(), s.load_s.end());
    const size_t slot = static_cast<size_t>(it - s.load_s.begin());
    s.slots[slot].push_back(k);
    s.load_s[slot] += durations[static_cast<size_t>(k)];
  }
  const auto mx = std::max_element(s.load_s.begin(), s.load_s.end());
  s.makespan_s = *mx;
  s.critical_slot = static_cast<int>(mx - s.load_s.begin());
  return s;
}

namespace {

// plan --check: every finished run of DIR costed as if it had not run (its own measurement
// hidden, so its task x method's other runs, the task's runs of its trainer or the default table
// price it), against the wall time it took
int print_plan_check(const std::vector<ExperimentSpec>& specs, const PlanOptions& o) {
  VILD_CHECK(
      !o.out_dir.empty(),
      "plan --check: give --out DIR, the experiment directory whose finished runs are checked");
  struct Row {
    std::string id, source;
    double predicted, measured;
  };
  std::vector<Row> rows;
  for (const auto& spec : specs) {
    const std::string dir = specs.size() == 1 ? o.out_dir : o.out_dir + "/" + spec.name;
    for (const auto& p : estimate_costs(spec, dir)) {
      if (!run_selected(p.run.id, o.only) || !p.finished || p.source != "measured") continue;
      const PlannedRun q = estimate_costs(spec, dir, {p.run.id})[static_cast<size_t>(p.index)];
      rows.push_back({specs.size() > 1 ? spec.name + ":" + p.run.id : p.run.id, q.source, q.total_s,
                      p.total_s});
    }
  }
  VILD_CHECK(!rows.empty(), "plan --check: ", o.out_dir, " has no finished run",
             o.only.empty() ? std::string() : " that --only '" + o.only + "' selects",
             " (a run is finished when its summary.json has wall_s and steps)");
  std::cout << fmt::format(
      "plan --check: {} finished run(s) in {}, each costed as if it had not run (from the other "
      "runs), against its measured wall time\n",
      rows.size(), o.out_dir);
  std::cout << fmt::format("  {:<40} {:>10} {:>10} {:>7}  {}\n", "run", "planned", "measured",
                           "error", "planned from");
  double sum_p = 0, sum_m = 0, worst = 0;
  int within = 0;
  std::vector<double> errors, planned, measured;
  std::string worst_id;
  for (const auto& r : rows) {
    const double err = r.predicted / r.measured - 1;
    std::cout << fmt::format("  {:<40} {:>10} {:>10} {:>+6.0f}%  {}\n", r.id,
                             format_duration(r.predicted), format_duration(r.measured), 100 * err,
                             r.source);
    sum_p += r.predicted;
    sum_m += r.measured;
    within += std::abs(err) <= 0.25;
    errors.push_back(std::abs(err));
    planned.push_back(r.predicted);
    measured.push_back(r.measured);
    if (std::abs(err) >= worst) {
      worst = std::abs(err);
      worst_id = r.id;
    }
  }
  std::sort(errors.begin(), errors.end());
  const size_t n = errors.size();
  const double median = n % 2 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  std::cout << fmt::format(
      "  within 25%: {} of {}; median error {:.0f}%, largest {:.0f}% ({}); all together planned "
      "{:.2f} core-hours, measured {:.2f} ({:+.0f}%)\n",
      within, n, 100 * median, 100 * worst, worst_id, sum_p / 3600, sum_m / 3600,
      100 * (sum_p / sum_m - 1));
  const int slots = o.cores > 0 ? o.cores : o.nodes * o.cores_per_node;
  if (slots > 0)
    std::cout << fmt::format(
        "  these runs on {} core(s), longest first: planned {}, at their measured costs {}\n",
        slots, format_duration(schedule_longest_first(planned, slots).makespan_s),
        format_duration(schedule_longest_first(measured, slots).makespan_s));
  return 0;
}

}  // namespace

int print_plan(const std::vector<ExperimentSpec>& specs, const PlanOptions& o) {
  if (o.check) return print_plan_check(specs, o);
  VILD_CHECK(o.cores > 0 || (o.nodes > 0 && o.cores_per_node > 0),
             "plan: give --cores C, or --nodes N --cores-per-node C");
  VILD_CHECK(!(o.cores > 0 && o.nodes > 0),
             "plan: give --cores or --nodes/--cores-per-node, not both");
  const int slots = o.cores > 0 ? o.cores : o.nodes * o.cores_per_node;
  const std::string where = o.cores > 0
                                ? fmt::format("{} cores", o.cores)
                                : fmt::format("{} nodes x {} cores", o.nodes, o.cores_per_node);
  // several specs: one schedule over all their runs; --out is then the parent of one directory per
  // spec
  std::vector<PlannedRun> costs;
  std::string name;
  for (const auto& spec : specs) {
    const std::string dir =
        specs.size() == 1 || o.out_dir.empty() ? o.out_dir : o.out_dir + "/" + spec.name;
    for (auto& p : estimate_costs(spec, dir)) {
      if (!run_selected(p.run.id, o.only)) continue;  // the costs still use every measured run
      if (specs.size() > 1) p.run.id = spec.name + ":" + p.run.id;
      costs.push_back(std::move(p));
    }
    name += (name.empty() ? "" : " + ") + spec.name;
  }
  VILD_CHECK(!costs.empty(), "plan: the spec has no runs",
             o.only.empty() ? std::string() : " that --only '" + o.only + "' selects");
  std::map<std::string, int> sources;
  std::vector<double> total, remaining;
  double work = 0, left_work = 0;
  for (const auto& p : costs) {
    ++sources[p.source.rfind("default", 0) == 0 ? "default table" : p.source];
    total.push_back(p.total_s);
    remaining.push_back(p.remaining_s);
    work += p.total_s;
    left_work += p.remaining_s;
  }
  const Schedule s = schedule_longest_first(total, slots);
  std::cout << fmt::format(
      "plan: experiment {}, {} runs on {} (one run per core, longest expected first)\n", name,
      costs.size(), where);
  std::string src;
  for (const auto& [k, v] : sources) src += (src.empty() ? "" : ", ") + fmt::format("{} {}", v, k);
  std::cout << fmt::format(
      "  costs (seconds per step): {}{}\n", src,
      o.out_dir.empty() ? " (no --out DIR: nothing measured)" : " (from " + o.out_dir + ")");
  const auto longest = std::max_element(
      costs.begin(), costs.end(),
      [](const PlannedRun& a, const PlannedRun& b) { return a.total_s < b.total_s; });
  std::cout << fmt::format(
      "  expected wall time of the whole spec: {} ({:.1f} core-hours of work; bounds: "
      "work / cores {}, longest run {})\n",
      format_duration(s.makespan_s), work / 3600.0, format_duration(work / slots),
      format_duration(longest->total_s));
  std::string path;
  double t = 0;
  const auto& crit = s.slots[static_cast<size_t>(s.critical_slot)];
  for (size_t i = 0; i < crit.size(); ++i) {
    const auto& p = costs[static_cast<size_t>(crit[i])];
    t += p.total_s;
    if (i < 8 || i + 1 == crit.size())
      path += fmt::format("\n    {:<40} {:>10}  {:.3g} s/step x {} steps ({})", p.run.id,
                          format_duration(p.total_s), p.rate, p.run.steps, p.source);
    else if (i == 8)
      path += fmt::format("\n    ... {} more run(s)", crit.size() - 9);
  }
  std::cout << fmt::format("  critical path (core {}, ends last at {}):{}\n", s.critical_slot,
                           format_duration(t), path);
  if (s.makespan_s <= longest->total_s * 1.05)
    std::cout << fmt::format(
        "  long pole: {} ({}): the wall time is one run's; more cores do not help, a faster "
        "run (or splitting it) would\n",
        longest->run.id, format_duration(longest->total_s));
  else
    std::cout << fmt::format(
        "  the cores are the limit: the wall time is {:.0f}% above work / cores; the longest "
        "run ({}, {}) fits {:.1f} times into it\n",
        100.0 * (s.makespan_s / (work / slots) - 1), longest->run.id,
        format_duration(longest->total_s), s.makespan_s / longest->total_s);
  if (!o.out_dir.empty()) {
    const Schedule r = schedule_longest_first(remaining, slots);
    int left = 0;
    for (double x : remaining) left += x > 0;
    std::cout << fmt::format(
        "  what is left in {}: {} runs, {:.1f} core-hours, expected wall time {}\n", o.out_dir,
        left, left_work / 3600.0, format_duration(r.makespan_s));
  }
  return 0;
}

}  // namespace vild::experiment
