#include "tools/experiment/runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "tools/experiment/launch.h"
#include "tools/experiment/run_files.h"
#include "vild/error.h"
#include "vild/logger.h"
#include "vild/run_dir.h"
#include "vild/run_lock.h"
#include "vild/shared_data.h"

namespace fs = std::filesystem;

namespace vild::experiment {

namespace {

volatile sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int sig) { g_stop = sig; }

enum class Status { kQueued, kRunning, kDone, kFailed };
const char* status_name(Status s) {
  switch (s) {
    case Status::kQueued: return "queued";
    case Status::kRunning: return "running";
    case Status::kDone: return "done";
    case Status::kFailed: return "failed";
  }
  return "?";
}

struct Job {
  RunSpec run;
  int index = 0;            // in the spec's run list (`run-one --index`, SLURM array task ids)
  Status status = Status::kQueued;
  bool resume = false;      // starts (or started) from a checkpoint
  pid_t pid = -1;
  int exit_code = 0;
  double started = 0;       // now_seconds() at start
  double step = 0, wall_s = 0;  // from progress.csv
  double recent_rate = std::numeric_limits<double>::quiet_NaN();  // s/step between its last two rows
  double done_wall_s = 0;   // from summary.json
  std::string note;
};

class Runner {
 public:
  Runner(const ExperimentSpec& spec, const RunnerOptions& o) : spec_(spec), o_(o) {
    vild_ = o.vild_path.empty() ? self_exe() : o.vild_path;
    threads_ = o.threads_per_run;
    if (threads_ <= 0) {
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      threads_ = std::clamp(cores / std::max(1, o.jobs), 1, 2);
    }
    tty_ = o.tty >= 0 ? o.tty == 1 : (isatty(STDOUT_FILENO) && std::getenv("TERM") &&
                                      std::string(std::getenv("TERM")) != "dumb");
    int index = 0;
    for (auto& r : expand_runs(spec, o.out_dir)) {
      const int i = index++;
      if (!selected(o, r.id)) continue;
      Job j;
      j.index = i;
      j.run = std::move(r);
      const RunState s = run_state(j.run.dir);
      if (s == RunState::kFinished) {
        j.status = Status::kDone;
        j.note = "finished earlier";
        read_summary(j);
      } else {
        j.resume = s == RunState::kInterrupted;
      }
      jobs_.push_back(std::move(j));
    }
    VILD_CHECK(!jobs_.empty(), "experiment '", spec.name, "': no run matches --only '", o.only, "'",
               o.only_ids_set ? " (failed: no run failed or was stopped; see `vild experiment status`)" : "");
  }

  int dry_run() {
    for (const auto& j : jobs_) {
      const char* what = j.status == Status::kDone ? "finished (skip)" : (j.resume ? "interrupted (resume)" : "new");
      std::cout << fmt::format("{:>3} {:<40} {}\n    {}\n", j.index, j.run.id, what,
                               quote_args(vild_, args_of(j)));
    }
    return 0;
  }

  int run() {
    t0_ = now_seconds();
    int skipped = 0, resumed = 0;
    for (const auto& j : jobs_) {
      skipped += j.status == Status::kDone;
      resumed += j.resume;
    }
    std::cout << fmt::format("experiment {}: {} runs ({} finished earlier, {} to resume, {} new), "
                             "{} at a time; run output in <run>/run.log, state in {}/state.json\n",
                             spec_.name, jobs_.size(), skipped, resumed,
                             jobs_.size() - skipped - resumed, o_.jobs, o_.out_dir);
    std::cout.flush();
    write_state();
    double last_render = -1e9, last_plain = now_seconds(), last_state = now_seconds();
    while (true) {
      if (g_stop) return stop_all();
      reap();
      start_jobs();
      const int active = count(Status::kRunning), queued = count(Status::kQueued);
      if (active == 0 && queued == 0) break;
      const double now = now_seconds();
      if (tty_ && now - last_render >= o_.refresh_s) {
        update_progress();
        render_table();
        last_render = now;
      } else if (!tty_ && now - last_plain >= o_.plain_every_s) {
        update_progress();
        std::cout << summary_line(true) << "\n";
        std::cout.flush();
        last_plain = now;
      }
      if (now - last_state >= 5.0) {
        update_progress();
        write_state();
        last_state = now;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    update_progress();
    if (tty_) render_table();
    write_state();
    const int failed = count(Status::kFailed);
    std::cout << summary_line(false) << "\n";
    if (failed) {
      std::cout << fmt::format("{} run(s) failed; rerun the same command to retry them (finished runs "
                               "are skipped):\n", failed);
      for (const auto& j : jobs_)
        if (j.status == Status::kFailed)
          std::cout << fmt::format("  {}: {} (log {})\n{}", j.run.id, j.note, log_path(j.run),
                                   tail_of_file(log_path(j.run), 5));
      return 1;
    }
    std::cout << fmt::format("all runs finished; tables and figures: vild experiment report {}\n", o_.out_dir);
    return 0;
  }

 private:
  int count(Status s) const {
    return static_cast<int>(std::count_if(jobs_.begin(), jobs_.end(), [s](const Job& j) { return j.status == s; }));
  }

  void read_summary(Job& j) {
    try {
      const Json s = read_json_file(RunDir{j.run.dir}.summary_json());
      j.done_wall_s = s.value("wall_s", 0.0);
      j.step = s.value("steps", 0.0);
    } catch (const std::exception&) {
    }
  }

  void event(const std::string& text) {
    if (tty_) {  // printed above the table: clear the table first
      clear_table();
      std::cout << text << "\n";
      render_table();
    } else {
      std::cout << fmt::format("[{}] {}\n", format_duration(now_seconds() - t0_), text);
    }
    std::cout.flush();
  }

  void start_jobs() {
    for (auto& j : jobs_) {
      if (count(Status::kRunning) >= o_.jobs) return;
      if (j.status != Status::kQueued) continue;
      start(j);
    }
  }

  void start(Job& j) {
    j.resume = prepare_run_dir(j.run);
    const pid_t pid = spawn_run(vild_, args_of(j), j.run, j.resume);
    j.pid = pid;
    j.status = Status::kRunning;
    j.started = now_seconds();
    event(fmt::format("{} {} ({} steps)", j.resume ? "resume" : "start ", j.run.id, j.run.steps));
    write_state();
  }

  void reap() {
    for (auto& j : jobs_) {
      if (j.status != Status::kRunning) continue;
      int st = 0;
      const pid_t r = waitpid(j.pid, &st, WNOHANG);
      if (r == 0) continue;
      j.pid = -1;
      j.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
      const bool finished = run_state(j.run.dir) == RunState::kFinished;
      if (j.exit_code == 0 && finished) {
        j.status = Status::kDone;
        read_summary(j);
        j.note = fmt::format("{:.0f} s", now_seconds() - j.started);
        event(fmt::format("done   {} in {}", j.run.id, format_duration(now_seconds() - j.started)));
      } else {
        j.status = Status::kFailed;
        j.note = j.exit_code == 0 ? "exited without summary.json" : fmt::format("exit code {}", j.exit_code);
        event(fmt::format("FAILED {} ({}); log {}:\n{}", j.run.id, j.note, log_path(j.run),
                          tail_of_file(log_path(j.run), 5)));
      }
      write_state();
    }
  }

  int stop_all() {
    const int sig = g_stop;
    if (tty_) clear_table();
    std::cout << fmt::format("\nstopping ({}): ending {} running run(s); rerun the same command to resume "
                             "them from their checkpoints\n",
                             sig == SIGINT ? "SIGINT" : (sig == SIGTERM ? "SIGTERM" : "signal"),
                             count(Status::kRunning));
    std::cout.flush();
    for (auto& j : jobs_)
      if (j.status == Status::kRunning) kill(j.pid, SIGTERM);
    const double deadline = now_seconds() + 20;
    while (now_seconds() < deadline) {
      bool any = false;
      for (auto& j : jobs_) {
        if (j.status != Status::kRunning) continue;
        int st = 0;
        if (waitpid(j.pid, &st, WNOHANG) == j.pid) {
          j.status = run_state(j.run.dir) == RunState::kFinished ? Status::kDone : Status::kQueued;
          j.pid = -1;
        } else {
          any = true;
        }
      }
      if (!any) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (auto& j : jobs_)
      if (j.status == Status::kRunning) {
        kill(j.pid, SIGKILL);
        waitpid(j.pid, nullptr, 0);
        j.status = Status::kQueued;
        j.pid = -1;
      }
    update_progress();
    write_state(true);
    int fresh = 0;
    for (const auto& j : jobs_)
      if (j.status == Status::kQueued && run_state(j.run.dir) == RunState::kNew && fs::exists(j.run.dir)) ++fresh;
    std::cout << summary_line(false) << "\n";
    if (fresh)
      std::cout << fmt::format("({} stopped run(s) had no checkpoint yet and will start over)\n", fresh);
    return 130;
  }

  void update_progress() {
    for (auto& j : jobs_) {
      if (j.status != Status::kRunning && !(j.status == Status::kQueued && j.resume)) continue;
      double s = 0, w = 0, rate = 0;
      if (last_progress(j.run.dir, &s, &w, &rate)) {
        j.step = s;
        j.wall_s = w;
        j.recent_rate = rate;
      }
    }
  }

  // seconds per env step: the run's own rate when it has one, else its task x method's, else all runs'
  double rate_of(const Job& j) const {
    auto own = [](const Job& x) -> double {
      if (x.status == Status::kDone && x.step > 0 && x.done_wall_s > 0) return x.done_wall_s / x.step;
      if (x.status == Status::kRunning && std::isfinite(x.recent_rate) && x.recent_rate > 0) return x.recent_rate;
      return -1;
    };
    if (own(j) > 0) return own(j);
    double sum = 0, n = 0, sum_all = 0, n_all = 0;
    for (const auto& x : jobs_) {
      const double r = own(x);
      if (r <= 0) continue;
      sum_all += r;
      ++n_all;
      if (x.run.task == j.run.task && x.run.method == j.run.method) {
        sum += r;
        ++n;
      }
    }
    return n > 0 ? sum / n : (n_all > 0 ? sum_all / n_all : -1);
  }

  double remaining_s(const Job& j) const {
    if (j.status == Status::kDone || j.status == Status::kFailed) return 0;
    const double r = rate_of(j);
    if (r <= 0) return -1;
    return std::max(0.0, (static_cast<double>(j.run.steps) - j.step) * r);
  }

  std::string eta() const {
    double total = 0, longest = 0;
    for (const auto& j : jobs_) {
      const double r = remaining_s(j);
      if (j.status == Status::kDone || j.status == Status::kFailed) continue;
      if (r < 0) return "?";
      total += r;
      if (j.status == Status::kRunning) longest = std::max(longest, r);
    }
    return format_duration(std::max(longest, total / std::max(1, o_.jobs)));
  }

  std::string summary_line(bool with_running) const {
    std::string s = fmt::format("[{}] {}/{} done, {} running, {} queued, {} failed; elapsed {}, ETA {}",
                                spec_.name, count(Status::kDone), jobs_.size(), count(Status::kRunning),
                                count(Status::kQueued), count(Status::kFailed),
                                format_duration(now_seconds() - t0_), eta());
    if (with_running)
      for (const auto& j : jobs_)
        if (j.status == Status::kRunning)
          s += fmt::format("\n    running {} {:.0f}/{} steps ({:.0f}%)", j.run.id, j.step, j.run.steps,
                           100.0 * j.step / static_cast<double>(j.run.steps));
    return s;
  }

  std::vector<std::string> table_lines() const {
    std::vector<std::string> lines = {summary_line(false)};
    const bool all = jobs_.size() <= 16;
    int shown_queued = 0, hidden_done = 0, hidden_queued = 0;
    for (const auto& j : jobs_) {
      if (!all && j.status == Status::kDone) {
        ++hidden_done;
        continue;
      }
      if (!all && j.status == Status::kQueued && shown_queued >= 3) {
        ++hidden_queued;
        continue;
      }
      if (j.status == Status::kQueued) ++shown_queued;
      std::string detail;
      if (j.status == Status::kRunning || j.status == Status::kDone || j.step > 0) {
        const double pct = 100.0 * j.step / static_cast<double>(j.run.steps);
        detail = fmt::format("{:>9.0f}/{:<9} {:>3.0f}%", j.step, j.run.steps, pct);
      } else {
        detail = fmt::format("{:>9}/{:<9}     ", 0, j.run.steps);
      }
      if (j.status == Status::kRunning) {
        const double r = remaining_s(j);
        detail += fmt::format("  running {}  left {}", format_duration(now_seconds() - j.started),
                              r < 0 ? "?" : format_duration(r));
      } else if (j.status == Status::kQueued && j.resume) {
        detail += "  (resumes from its checkpoint)";
      } else if (!j.note.empty()) {
        detail += "  " + j.note;
      }
      lines.push_back(fmt::format("  {:<8} {:<40} {}", status_name(j.status), j.run.id, detail));
    }
    if (hidden_done) lines.push_back(fmt::format("  ... {} done run(s) not shown", hidden_done));
    if (hidden_queued) lines.push_back(fmt::format("  ... {} more queued", hidden_queued));
    return lines;
  }

  void clear_table() {
    if (table_height_ == 0) return;
    std::cout << fmt::format("\033[{}F\033[J", table_height_);  // up to the table's first line, clear below
    table_height_ = 0;
  }

  void render_table() {
    clear_table();
    const auto lines = table_lines();
    for (const auto& l : lines) std::cout << l << "\033[K\n";
    table_height_ = 0;
    for (const auto& l : lines) table_height_ += 1 + static_cast<int>(std::count(l.begin(), l.end(), '\n'));
    std::cout.flush();
  }

  void write_state(bool stopped = false) {
    Json runs = Json::array();
    for (const auto& j : jobs_) {
      Json r = Json::object();
      r["id"] = j.run.id;
      r["task"] = j.run.task;
      r["method"] = j.run.method;
      r["seed"] = static_cast<int64_t>(j.run.seed);
      r["dir"] = j.run.dir;
      r["status"] = status_name(j.status);
      r["resume"] = j.resume;
      r["step"] = j.step;
      r["steps"] = j.run.steps;
      if (j.pid > 0) r["pid"] = static_cast<int64_t>(j.pid);
      if (j.status == Status::kFailed) r["exit_code"] = j.exit_code;
      if (!j.note.empty()) r["note"] = j.note;
      runs.push_back(std::move(r));
    }
    Json s = Json::object();
    s["experiment"] = spec_.name;
    s["jobs"] = o_.jobs;
    s["runner_pid"] = static_cast<int64_t>(getpid());
    s["active"] = !stopped && (count(Status::kRunning) + count(Status::kQueued) > 0);
    s["updated_unix"] = static_cast<int64_t>(std::time(nullptr));
    s["done"] = count(Status::kDone);
    s["running"] = count(Status::kRunning);
    s["queued"] = count(Status::kQueued);
    s["failed"] = count(Status::kFailed);
    s["eta"] = eta();
    s["runs"] = std::move(runs);
    atomic_write_file(o_.out_dir + "/state.json", dump_json(s, 2) + "\n");
  }

  const ExperimentSpec& spec_;
  RunnerOptions o_;
  std::string vild_;
  int threads_ = 1;

  // the run's command line; the spec's --threads unless more threads per run were asked for
  std::vector<std::string> args_of(const Job& j) const {
    return run_args(j.run, j.resume, threads_);
  }
  bool tty_ = false;
  std::vector<Job> jobs_;
  double t0_ = 0;
  int table_height_ = 0;
};

struct SignalGuard {
  struct sigaction old_int{}, old_term{}, old_hup{};
  SignalGuard() {
    g_stop = 0;
    struct sigaction sa{};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    sigaction(SIGHUP, &sa, &old_hup);
  }
  ~SignalGuard() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
  }
};

}  // namespace

std::vector<std::string> with_run_threads(std::vector<std::string> args, int threads) {
  for (size_t i = 0; i + 1 < args.size(); ++i)
    if (args[i] == "--threads") {
      args[i + 1] = std::to_string(threads);
      return args;
    }
  args.insert(args.end(), {"--threads", std::to_string(threads)});
  return args;
}

bool selected(const RunnerOptions& o, const std::string& id) {
  if (o.only_ids_set) return o.only_ids.count(id) > 0 || (!o.only.empty() && run_selected(id, o.only));
  return run_selected(id, o.only);
}

bool run_selected(const std::string& id, const std::string& only) {
  if (only.empty()) return true;
  size_t start = 0;
  while (start <= only.size()) {
    const size_t end = std::min(only.find(',', start), only.size());
    const std::string part = only.substr(start, end - start);
    if (!part.empty() && id.find(part) != std::string::npos) return true;
    start = end + 1;
  }
  return false;
}

void check_data(const ExperimentSpec& spec, const std::set<std::string>& tasks) {
  for (const auto& t : spec.tasks)
    for (const auto& f : tasks.count(t.id) ? t.demos : std::vector<std::string>{})
      VILD_CHECK(file_exists(f), "experiment '", spec.name, "', task '", t.id, "': demonstration file '", f,
                 "' not found; point --data (or $VILD_DATA) at the directory holding <env>/<files> "
                 "(the authors' TRAJ_h5; by default datasets/vild/TRAJ_h5 in $VILD_SHARED_DIR or in "
                 "the shared folder found when vild was configured: '",
                 shared_data_dir(), "'), or collect them with `vild collect`");
}

void ensure_spec_copy(const ExperimentSpec& spec, const std::string& spec_path, const std::string& out_dir) {
  const std::string spec_copy = out_dir + "/spec.json";
  if (file_exists(spec_copy)) {
    const Json old = read_json_file(spec_copy);
    VILD_CHECK(old.dump() == spec.raw.dump(), out_dir, " holds runs of a different spec (", spec_copy,
               " differs from ", spec_path, "); use another --out, or delete ", spec_copy,
               " if the change is harmless (the runs already there are kept and reused)");
  } else {
    atomic_write_file(spec_copy, spec.raw.dump(2) + "\n");
  }
}

int run_experiment(const ExperimentSpec& spec, const std::string& spec_path, const RunnerOptions& o) {
  VILD_CHECK(o.jobs >= 1, "--jobs: must be >= 1, got ", o.jobs);
  VILD_CHECK(!o.out_dir.empty(), "--out: an experiment directory is required");
  // the data must exist before anything starts
  std::set<std::string> used;  // the tasks of the selected runs (--only)
  for (const auto& r : expand_runs(spec, o.out_dir))
    if (selected(o, r.id)) used.insert(r.task);
  check_data(spec, used);
  Runner runner(spec, o);
  if (o.dry_run) return runner.dry_run();
  make_dirs(o.out_dir);
  RunLock lock(o.out_dir + "/runner.lock", "experiment directory " + o.out_dir + " (another `vild experiment run`)");
  ensure_spec_copy(spec, spec_path, o.out_dir);
  SignalGuard guard;
  return runner.run();
}

}  // namespace vild::experiment
