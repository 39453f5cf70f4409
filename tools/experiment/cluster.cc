#include "tools/experiment/cluster.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>

#include "tools/experiment/launch.h"
#include "tools/experiment/run_files.h"
#include "tools/experiment/runner.h"
#include "vild/error.h"
#include "vild/logger.h"
#include "vild/run_dir.h"
#include "vild/run_lock.h"

namespace fs = std::filesystem;

namespace vild::experiment {

namespace {

volatile sig_atomic_t g_signal = 0;
extern "C" void on_run_one_signal(int sig) { g_signal = sig; }

std::string env_or(const char* name, const std::string& fallback = {}) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

std::string host_name() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

std::string attempt_path(const RunSpec& r) { return r.dir + "/attempt.json"; }

std::string absolute(const std::string& p) { return fs::absolute(p).lexically_normal().string(); }

/// runs a command (argv, no shell) and returns its exit code and standard output; -1 when it could
/// not be started. Its stderr goes to /dev/null unless keep_stderr.
int capture(const std::vector<std::string>& cmd, std::string* out, bool keep_stderr = false) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return -1;
  }
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    if (!keep_stderr) {
      const int nul = open("/dev/null", O_WRONLY);
      if (nul >= 0) dup2(nul, STDERR_FILENO);
    } else {
      dup2(fds[1], STDERR_FILENO);
    }
    close(fds[0]);
    close(fds[1]);
    std::vector<std::string> a = cmd;
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  close(fds[1]);
  std::string text;
  std::array<char, 4096> buf{};
  ssize_t n;
  while ((n = read(fds[0], buf.data(), buf.size())) > 0)
    text.append(buf.data(), static_cast<size_t>(n));
  close(fds[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  if (out) *out = text;
  if (!WIFEXITED(st)) return -1;
  return WEXITSTATUS(st) == 127 ? -1 : WEXITSTATUS(st);
}

bool program_exists(const std::string& name) {
  return capture({"sh", "-c", "command -v " + name}, nullptr) == 0;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string l;
  while (std::getline(ss, l))
    if (!l.empty()) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// "0-3,7,9-12" for {0,1,2,3,7,9,10,11,12}
std::string index_ranges(const std::vector<int>& sorted) {
  std::string s;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    s += (s.empty() ? "" : ",") +
         (j == i ? std::to_string(sorted[i])
                 : std::to_string(sorted[i]) + "-" + std::to_string(sorted[j]));
    i = j + 1;
  }
  return s;
}

// ---------------------------------------------------------------- run status

struct SlurmTask {
  std::string state;  // PENDING, RUNNING, ... (squeue) or COMPLETED, FAILED, CANCELLED ... (sacct)
  std::string job;    // <array job>_<task>
};

/// the array jobs submitted for DIR (DIR/slurm/jobs.json), newest last
std::vector<std::string> submitted_jobs(const std::string& out_dir) {
  std::vector<std::string> ids;
  const Json j = read_json_or_null(out_dir + "/slurm/jobs.json");
  if (j.is_array())
    for (const auto& x : j)
      if (x.contains("job_id")) ids.push_back(x.at("job_id").get<std::string>());
  return ids;
}

/// squeue's view of DIR's array tasks: index -> state; `ok` false when squeue did not answer
std::map<int, SlurmTask> squeue_tasks(const std::vector<std::string>& jobs, bool* ok) {
  std::map<int, SlurmTask> out;
  *ok = false;
  if (jobs.empty() || !program_exists("squeue")) return out;
  std::string ids;
  for (const auto& j : jobs) ids += (ids.empty() ? "" : ",") + j;
  std::string text;
  if (capture({"squeue", "-h", "-r", "-j", ids, "-o", "%F|%K|%T"}, &text) != 0) return out;
  *ok = true;
  for (const auto& l : split_lines(text)) {
    const auto f = split(l, '|');
    if (f.size() != 3) continue;
    try {
      const int idx = std::stoi(f[1]);
      out[idx] = SlurmTask{f[2], f[0] + "_" + f[1]};  // later submissions overwrite earlier ones
    } catch (const std::exception&) {
    }
  }
  return out;
}

/// sacct's final states of DIR's array tasks (when accounting is enabled): index -> state
std::map<int, SlurmTask> sacct_tasks(const std::vector<std::string>& jobs) {
  std::map<int, SlurmTask> out;
  if (jobs.empty() || !program_exists("sacct")) return out;
  std::string ids;
  for (const auto& j : jobs) ids += (ids.empty() ? "" : ",") + j;
  std::string text;
  if (capture({"sacct", "-n", "-P", "-X", "-j", ids, "-o", "JobID,State,ExitCode"}, &text) != 0)
    return out;
  for (const auto& l : split_lines(text)) {
    const auto f = split(l, '|');
    if (f.size() < 3) continue;
    const auto us = f[0].find('_');
    if (us == std::string::npos) continue;
    try {
      out[std::stoi(f[0].substr(us + 1))] = SlurmTask{f[1] + " exit " + f[2], f[0]};
    } catch (const std::exception&) {
    }
  }
  return out;
}

bool pid_alive_here(const Json& attempt) {
  if (!attempt.contains("pid") || attempt.value("host", Json("")).get<std::string>() != host_name())
    return false;
  const pid_t pid = static_cast<pid_t>(attempt.at("pid").get<int64_t>());
  if (pid <= 0 || kill(pid, 0) != 0) return false;
  // the pid may have been reused: it must still be a run-one of this run
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline");
  std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return cmd.find("run-one") != std::string::npos || cmd.find("--backend") != std::string::npos;
}

struct RunStatus {
  RunSpec run;
  int index = 0;
  std::string status;  // done, running, queued, failed, stopped, new
  std::string detail;
  std::string slurm_log;  // the array task's output file, when known
  double step = 0;
};

std::vector<RunStatus> collect_status(const ExperimentSpec& spec, const std::string& out_dir,
                                      bool* squeue_ok, bool* local_runner_active) {
  std::vector<RunStatus> out;
  const auto jobs = submitted_jobs(out_dir);
  bool sq_ok = false;
  const auto sq = squeue_tasks(jobs, &sq_ok);
  const auto sa = sq_ok ? sacct_tasks(jobs) : std::map<int, SlurmTask>{};
  // a local runner holds runner.lock exclusively (run-one ranks share it)
  const std::string runner_lock = out_dir + "/runner.lock";
  const bool local =
      fs::exists(runner_lock) && !RunLock::try_lock(runner_lock, RunLock::Mode::kShared).held();
  std::map<std::string, std::string> local_state;
  const Json st = read_json_or_null(out_dir + "/state.json");
  if (st.is_object() && st.contains("runs"))
    for (const auto& r : st.at("runs"))
      local_state[r.at("id").get<std::string>()] = r.at("status").get<std::string>();
  int index = 0;
  for (auto& run : expand_runs(spec, out_dir)) {
    RunStatus s;
    s.index = index++;
    s.run = run;
    double wall = 0;
    (void)last_progress(run.dir, &s.step, &wall);
    const RunState rs = run_state(run.dir);
    const Json att = read_json_or_null(attempt_path(run));
    const std::string att_status =
        att.is_object() ? att.value("status", Json("")).get<std::string>() : "";
    if (att.is_object() && att.contains("slurm_job"))
      s.slurm_log = out_dir + "/slurm/logs/" + att.at("slurm_job").get<std::string>() + ".out";
    const auto q = sq.find(s.index);
    const auto a = sa.find(s.index);
    if (rs == RunState::kFinished) {
      s.status = "done";
    } else if (q != sq.end() && (q->second.state == "RUNNING" || q->second.state == "COMPLETING")) {
      s.status = "running";
      s.detail = "slurm " + q->second.job;
    } else if (att_status == "running" && pid_alive_here(att)) {
      s.status = "running";
      s.detail = fmt::format("pid {} on {}", att.at("pid").get<int64_t>(),
                             att.at("host").get<std::string>());
    } else if (q != sq.end()) {
      s.status = "queued";
      s.detail = "slurm " + q->second.job + " " + q->second.state;
    } else if (local && local_state.count(run.id) &&
               (local_state[run.id] == "running" || local_state[run.id] == "queued")) {
      s.status = local_state[run.id];
      s.detail = "local runner";
    } else if (att_status == "running" && att.contains("slurm_job") && !sq_ok) {
      s.status = "running";  // squeue did not answer: trust the record
      s.detail = "slurm " + att.at("slurm_job").get<std::string>() + " (squeue did not answer)";
    } else if (att_status == "running") {
      s.status = "failed";
      s.detail =
          "its process is gone without a result (killed, preempted, timed out or node failure)";
    } else if (att_status == "failed") {
      s.status = "failed";
      s.detail = att.value("note", Json("failed")).get<std::string>();
    } else if (local_state.count(run.id) && local_state[run.id] == "failed") {
      s.status = "failed";
      s.detail = "local runner";
    } else if (rs == RunState::kInterrupted) {
      s.status = "stopped";
      s.detail = "resumes from its checkpoint";
    } else {
      s.status = "new";
    }
    if (s.status == "failed" && a != sa.end()) s.detail += "; sacct: " + a->second.state;
    out.push_back(std::move(s));
  }
  if (squeue_ok) *squeue_ok = sq_ok;
  if (local_runner_active) *local_runner_active = local;
  return out;
}

// ---------------------------------------------------------------- run-one

void write_attempt(const RunSpec& r, Json a) {
  a["updated_unix"] = static_cast<int64_t>(std::time(nullptr));
  atomic_write_file(attempt_path(r), a.dump(2) + "\n");
}

struct SignalsToFlag {
  struct sigaction old_int {
  }, old_term{}, old_hup{};
  SignalsToFlag() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_run_one_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    sigaction(SIGHUP, &sa, &old_hup);
  }
  ~SignalsToFlag() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
  }
};

/// the run-one path for a run of the expanded list (run-one and the MPI ranks)
int run_one_run(const ExperimentSpec& spec, const RunSpec& run, int index, const RunOneOptions& o,
                const std::string& vild) {
  const std::string tag = fmt::format("[{}] {}", index, run.id);
  if (run_state(run.dir) == RunState::kFinished) {
    std::cout << tag << ": finished earlier (skip)\n";
    return 0;
  }
  make_dirs(o.out_dir + "/locks");
  const RunLock runner_lock = RunLock::try_lock(o.out_dir + "/runner.lock", RunLock::Mode::kShared);
  VILD_CHECK(runner_lock.held(), "a local `vild experiment run` is using ", o.out_dir, " (",
             o.out_dir, "/runner.lock is locked); stop it before running its runs elsewhere");
  const RunLock run_lock = RunLock::try_lock(fmt::format("{}/locks/{}.lock", o.out_dir, index),
                                             RunLock::Mode::kExclusive);
  if (!run_lock.held()) {
    std::cout << tag << ": another process is running it (" << o.out_dir << "/locks/" << index
              << ".lock is locked); nothing to do\n";
    return 75;
  }
  if (run_state(run.dir) == RunState::kFinished) {  // finished while we waited for the lock
    std::cout << tag << ": finished earlier (skip)\n";
    return 0;
  }
  const bool resume = prepare_run_dir(run);
  Json att = Json::object();
  att["index"] = index;
  att["id"] = run.id;
  att["experiment"] = spec.name;
  att["status"] = "running";
  att["host"] = host_name();
  att["pid"] = static_cast<int64_t>(getpid());
  att["resume"] = resume;
  att["started_unix"] = static_cast<int64_t>(std::time(nullptr));
  const std::string array_job = env_or("SLURM_ARRAY_JOB_ID"),
                    array_task = env_or("SLURM_ARRAY_TASK_ID");
  if (!array_job.empty()) {
    att["slurm_job"] = array_job + "_" + array_task;
  }
  if (!env_or("SLURM_JOB_ID").empty()) {
    att["slurm_job_id"] = env_or("SLURM_JOB_ID");
  }
  if (!env_or("OMPI_COMM_WORLD_RANK").empty()) {
    att["mpi_rank"] = env_or("OMPI_COMM_WORLD_RANK");
  }
  write_attempt(run, att);

  SignalsToFlag signals;
  const auto args = run_args(run, resume, o.threads_per_run);
  std::cout << fmt::format("{}: {} ({} steps): {}\n", tag, resume ? "resume" : "start", run.steps,
                           quote_args(vild, args));
  std::cout.flush();
  const double t0 = now_seconds();
  const pid_t pid = spawn_run(vild, args, run, resume);
  int st = 0;
  bool forwarded = false;
  while (true) {
    const pid_t r = waitpid(pid, &st, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) break;
    if (g_signal && !forwarded) {
      kill(pid,
           SIGTERM);  // the run ends at its next step; it resumes from its checkpoint next time
      forwarded = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  const bool finished = run_state(run.dir) == RunState::kFinished;
  att["exit_code"] = code;
  att["ended_unix"] = static_cast<int64_t>(std::time(nullptr));
  if (code == 0 && finished) {
    att["status"] = "done";
    write_attempt(run, att);
    std::cout << fmt::format("{}: done in {}\n", tag, format_duration(now_seconds() - t0));
    return 0;
  }
  const std::string note =
      g_signal
          ? fmt::format("stopped by signal {} (exit code {})", static_cast<int>(g_signal), code)
          : (code == 0 ? "exited without summary.json" : fmt::format("exit code {}", code));
  att["status"] = "failed";
  att["note"] = note;
  write_attempt(run, att);
  std::cout << fmt::format("{}: FAILED ({}); log {}:\n{}", tag, note, log_path(run),
                           tail_of_file(log_path(run), 5));
  return code == 0 ? 1 : code;
}

}  // namespace

int run_one(const ExperimentSpec& spec, const std::string& spec_path, const RunOneOptions& o) {
  VILD_CHECK(!o.out_dir.empty(), "--out: an experiment directory is required");
  const auto runs = expand_runs(spec, o.out_dir);
  VILD_CHECK(o.index >= 0 && o.index < static_cast<int>(runs.size()), "--index: experiment '",
             spec.name, "' has runs 0..", runs.size() - 1, ", got ", o.index,
             " (`vild experiment run SPEC --out DIR --dry-run` lists them with their index)");
  const RunSpec& run = runs[static_cast<size_t>(o.index)];
  check_data(spec, {run.task});
  make_dirs(o.out_dir);
  ensure_spec_copy(spec, spec_path, o.out_dir);
  return run_one_run(spec, run, o.index, o, o.vild_path.empty() ? self_exe() : o.vild_path);
}

std::set<std::string> failed_run_ids(const ExperimentSpec& spec, const std::string& out_dir) {
  std::set<std::string> ids;
  for (const auto& s : collect_status(spec, out_dir, nullptr, nullptr))
    if (s.status == "failed" || s.status == "stopped") ids.insert(s.run.id);
  return ids;
}

int print_status(const std::string& out_dir, const std::string& data_dir) {
  const std::string spec_copy = out_dir + "/spec.json";
  VILD_CHECK(file_exists(spec_copy), out_dir,
             " has no spec.json (is it an experiment directory of "
             "`vild experiment run`?)");
  const auto spec = parse_spec(read_json_file(spec_copy), SpecContext{data_dir, out_dir, out_dir});
  bool sq_ok = false, local = false;
  const auto all = collect_status(spec, out_dir, &sq_ok, &local);
  std::map<std::string, int> n;
  for (const auto& s : all) ++n[s.status];
  const Json st = read_json_or_null(out_dir + "/state.json");
  const auto jobs = submitted_jobs(out_dir);
  std::string engines;
  if (st.is_object())
    engines += fmt::format("; local runner {}{}", local ? "active" : "not running",
                           local ? ", ETA " + st.value("eta", Json("?")).get<std::string>() : "");
  if (!jobs.empty())
    engines += fmt::format("; SLURM array job(s) {}{}", jobs.back(),
                           sq_ok ? "" : " (squeue did not answer)");
  std::cout << fmt::format(
      "experiment {}: {} runs: {} done, {} running, {} queued, {} failed, {} stopped, "
      "{} not started{}\n",
      spec.name, all.size(), n["done"], n["running"], n["queued"], n["failed"], n["stopped"],
      n["new"], engines);
  for (const auto& s : all) {
    const std::string st_name = s.status == "new" ? "-" : s.status;
    std::cout << fmt::format("  {:>3} {:<8} {:<40} {:>9.0f}/{:<9} {}\n", s.index, st_name, s.run.id,
                             s.step, s.run.steps, s.detail);
  }
  int failed = 0;
  for (const auto& s : all) {
    if (s.status != "failed") continue;
    if (failed++ == 0)
      std::cout
          << "failed runs (resubmit them with `--only failed`; finished runs are never rerun):\n";
    std::cout << fmt::format("  {} ({}): log {}\n{}", s.run.id, s.detail, log_path(s.run),
                             tail_of_file(log_path(s.run), 5));
    if (!s.slurm_log.empty() && file_exists(s.slurm_log))
      std::cout << fmt::format("    slurm output {}:\n{}", s.slurm_log,
                               tail_of_file(s.slurm_log, 5));
  }
  return 0;
}

// ---------------------------------------------------------------- SLURM

int submit_slurm(const ExperimentSpec& spec, const RunnerOptions& ro, const SlurmOptions& so) {
  VILD_CHECK(!ro.out_dir.empty(), "--out: an experiment directory is required");
  VILD_CHECK(so.cpus_per_run >= 1, "--cpus-per-run: must be >= 1, got ", so.cpus_per_run);
  VILD_CHECK(so.max_parallel >= 0, "--max-parallel: must be >= 0 (0: no limit), got ",
             so.max_parallel);
  const std::string out = absolute(ro.out_dir);
  const auto runs = expand_runs(spec, out);
  std::vector<int> todo;
  std::set<std::string> tasks;
  int finished = 0, selected_n = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (!selected(ro, runs[i].id)) continue;
    ++selected_n;
    if (run_state(runs[i].dir) == RunState::kFinished) {
      ++finished;
      continue;
    }
    todo.push_back(static_cast<int>(i));
    tasks.insert(runs[i].task);
  }
  VILD_CHECK(selected_n > 0 || ro.only_ids_set, "experiment '", spec.name,
             "': no run matches --only '", ro.only, "'");
  check_data(spec, tasks);
  const std::string vild = ro.vild_path.empty() ? self_exe() : absolute(ro.vild_path);
  const std::string array =
      index_ranges(todo) + (so.max_parallel > 0 ? "%" + std::to_string(so.max_parallel) : "");
  // the array task's command: run-one of its index, reading the same spec and data
  std::vector<std::string> task_args = {
      "experiment", "run-one", so.spec_path, "--out", out, "--index", "${SLURM_ARRAY_TASK_ID}"};
  if (!so.data_dir.empty()) task_args.insert(task_args.end(), {"--data", so.data_dir});
  if (so.cpus_per_run > 1)
    task_args.insert(task_args.end(), {"--threads-per-run", std::to_string(so.cpus_per_run)});
  task_args.insert(task_args.end(), {"--vild", vild});
  std::string script = "#!/bin/bash\n";
  script += fmt::format(
      "# written by `vild experiment run --backend slurm`: task i of the array runs the run\n"
      "# that `vild experiment run {} --out {} --dry-run` lists as i\n",
      so.spec_path, out);
  script += fmt::format("#SBATCH --job-name=vild-{}\n", spec.name);
  script += "#SBATCH --ntasks=1\n";
  script += fmt::format("#SBATCH --cpus-per-task={}\n", so.cpus_per_run);
  if (!so.partition.empty()) script += fmt::format("#SBATCH --partition={}\n", so.partition);
  if (!so.time_limit.empty()) script += fmt::format("#SBATCH --time={}\n", so.time_limit);
  script += fmt::format("#SBATCH --output={}/slurm/logs/%A_%a.out\n", out);
  script += "#SBATCH --open-mode=append\n";
  std::string cmd = quote_args(vild, task_args);
  // the index must expand in the script: unquote it
  const std::string quoted_idx = "'${SLURM_ARRAY_TASK_ID}'";
  const auto pos = cmd.find(quoted_idx);
  if (pos != std::string::npos) cmd.replace(pos, quoted_idx.size(), "\"${SLURM_ARRAY_TASK_ID}\"");
  script += "set -u\n";
  script +=
      "echo \"== $(date '+%F %T') array task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} on "
      "$(hostname)\"\n";
  script += "exec " + cmd + "\n";
  const std::string script_path = out + "/slurm/" + spec.name + ".sbatch";
  std::vector<std::string> sbatch = {"sbatch", "--parsable", "--array=" + array};
  sbatch.insert(sbatch.end(), so.sbatch_args.begin(), so.sbatch_args.end());
  sbatch.push_back(script_path);
  if (ro.dry_run) {
    std::cout << script << "\n";
    std::cout << (todo.empty() ? std::string("nothing to submit: every selected run is finished")
                               : quote_args("", sbatch).substr(1))
              << "\n";
    return 0;
  }
  if (todo.empty()) {
    std::cout << fmt::format(
        "experiment {}: all {} selected runs are finished; nothing to submit\n", spec.name,
        selected_n);
    return 0;
  }
  VILD_CHECK(program_exists("sbatch"),
             "--backend slurm: `sbatch` not found on PATH (is this a SLURM login "
             "node? tools/slurm/local_cluster.sh starts a one-node cluster for trying it)");
  make_dirs(out + "/slurm/logs");
  ensure_spec_copy(spec, so.spec_path, out);
  atomic_write_file(script_path, script);
  fs::permissions(script_path,
                  fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
  std::string text;
  const int rc = capture(sbatch, &text, true);
  VILD_CHECK(rc == 0, "sbatch failed (exit code ", rc, "): ", text,
             "; command: ", quote_args("", sbatch));
  std::string job = split_lines(text).empty() ? "" : split_lines(text).back();
  job = job.substr(0, job.find(';'));  // --parsable: "<id>[;<cluster>]"
  Json jobs = read_json_or_null(out + "/slurm/jobs.json");
  if (!jobs.is_array()) jobs = Json::array();
  Json rec = Json::object();
  rec["job_id"] = job;
  rec["array"] = array;
  rec["script"] = script_path;
  rec["submitted_unix"] = static_cast<int64_t>(std::time(nullptr));
  rec["runs"] = static_cast<int64_t>(todo.size());
  jobs.push_back(std::move(rec));
  atomic_write_file(out + "/slurm/jobs.json", jobs.dump(2) + "\n");
  std::cout << fmt::format(
      "experiment {}: submitted array job {} ({} runs, --array={}; {} finished earlier); "
      "script {}\nfollow it with: vild experiment status {}\n",
      spec.name, job, todo.size(), array, finished, script_path, out);
  return 0;
}

// ---------------------------------------------------------------- MPI

int run_mpi(const ExperimentSpec& spec, const std::string& spec_path, const RunnerOptions& ro) {
  VILD_CHECK(!ro.out_dir.empty(), "--out: an experiment directory is required");
  const std::string rank_s =
      env_or("OMPI_COMM_WORLD_RANK", env_or("PMIX_RANK", env_or("PMI_RANK")));
  const std::string size_s = env_or("OMPI_COMM_WORLD_SIZE", env_or("PMI_SIZE"));
  VILD_CHECK(!rank_s.empty() && !size_s.empty(),
             "--backend mpi: no MPI rank in the environment "
             "(OMPI_COMM_WORLD_RANK/SIZE, PMI_RANK/SIZE); start it as `mpirun -n R vild experiment "
             "run SPEC "
             "--out DIR --backend mpi`");
  const int rank = std::stoi(rank_s), size = std::stoi(size_s);
  VILD_CHECK(size >= 1 && rank >= 0 && rank < size, "--backend mpi: rank ", rank, " of ", size,
             " is not valid");
  const std::string job =
      env_or("OMPI_MCA_ess_base_jobid", env_or("PMIX_NAMESPACE", env_or("PMI_JOBID", "?")));
  const auto runs = expand_runs(spec, ro.out_dir);
  const std::string sched_path = ro.out_dir + "/mpi/schedule.json";
  std::vector<int> mine;
  if (rank == 0) {
    std::set<std::string> tasks;
    for (const auto& r : runs)
      if (selected(ro, r.id)) tasks.insert(r.task);
    check_data(spec, tasks);
    make_dirs(ro.out_dir + "/mpi");
    ensure_spec_copy(spec, spec_path, ro.out_dir);
    // the schedule: the selected unfinished runs, longest expected first, onto the least loaded
    // rank
    const auto costs = estimate_costs(spec, ro.out_dir);
    std::vector<int> todo;
    std::vector<double> dur;
    for (size_t i = 0; i < costs.size(); ++i) {
      if (!selected(ro, costs[i].run.id) || costs[i].remaining_s <= 0) continue;
      todo.push_back(static_cast<int>(i));
      dur.push_back(costs[i].remaining_s);
    }
    const Schedule s = schedule_longest_first(dur, size);
    Json ranks = Json::array();
    for (int r = 0; r < size; ++r) {
      Json a = Json::array();
      for (int k : s.slots[static_cast<size_t>(r)]) a.push_back(todo[static_cast<size_t>(k)]);
      ranks.push_back(std::move(a));
    }
    Json sj = Json::object();
    sj["job"] = job;
    sj["size"] = size;
    sj["ranks"] = std::move(ranks);
    sj["expected_s"] = s.makespan_s;
    atomic_write_file(sched_path, sj.dump(2) + "\n");
    for (int k : s.slots[0]) mine.push_back(todo[static_cast<size_t>(k)]);
    std::cout << fmt::format(
        "experiment {} (mpi, {} ranks): {} runs to do, expected wall time {} "
        "(longest expected first; schedule in {})\n",
        spec.name, size, todo.size(), format_duration(s.makespan_s), sched_path);
  } else {
    // rank 0 writes the schedule of this mpirun (its job id); bounded wait
    const double deadline = now_seconds() + 300;
    while (true) {
      const Json sj = read_json_or_null(sched_path);
      if (sj.is_object() && sj.value("job", Json("")).get<std::string>() == job &&
          sj.at("size").get<int64_t>() == size) {
        for (const auto& x : sj.at("ranks")[static_cast<size_t>(rank)])
          mine.push_back(static_cast<int>(x.get<int64_t>()));
        break;
      }
      VILD_CHECK(now_seconds() < deadline, "--backend mpi, rank ", rank,
                 ": rank 0 wrote no schedule for job ", job, " in ", sched_path,
                 " within 300 s (see rank 0's output)");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  RunOneOptions o;
  o.out_dir = ro.out_dir;
  o.vild_path = ro.vild_path;
  o.threads_per_run = std::max(1, ro.threads_per_run);
  const std::string vild = ro.vild_path.empty() ? self_exe() : ro.vild_path;
  int failed = 0;
  for (int idx : mine) {
    if (g_signal) break;
    const int rc = run_one_run(spec, runs[static_cast<size_t>(idx)], idx, o, vild);
    failed += rc != 0;
    if (g_signal) break;
  }
  std::cout << fmt::format("rank {}: {} run(s), {} failed{}\n", rank, mine.size(), failed,
                           g_signal ? " (stopped by a signal)" : "");
  return g_signal ? 130 : (failed ? 1 : 0);
}

}  // namespace vild::experiment
