// `vild experiment run-one | status | plan` and the SLURM / MPI backends without the engines: the
// schedule, the cost model, the array script, the attempt records and `--only failed`.
// (tests/cluster/cluster_test.cc runs them against a real SLURM cluster and mpirun.)
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/tools/test_util.h"
#include "tools/experiment/cluster.h"
#include "tools/experiment/plan.h"
#include "tools/experiment/run_files.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

std::string fresh_dir(const std::string& name) { return test::fresh_dir("clcli", name); }

void write_file(const std::string& path, const std::string& text) { test::write_text(path, text); }

std::string read_file(const std::string& path) { return test::read_text(path); }

// 1 task x 2 methods x 2 seeds = runs 0 p/a/seed1, 1 p/b/seed1, 2 p/a/seed2, 3 p/b/seed2
const char* kSpec = R"J({
  "name": "four", "seeds": [1, 2], "steps": 600,
  "common_args": {"train": ["--quiet", "--torch-threads", "1", "--threads", "1", "--eval-every", "200",
                            "--eval-episodes", "1", "--algo", "trpo", "--trpo.batch-size", "200"]},
  "tasks": [{"id": "p", "env": "Pendulum-v0"}],
  "methods": [{"id": "a"}, {"id": "b", "args": ["--algo", "sac"]}]})J";

void fake_finished(const std::string& run, double steps, double wall_s) {
  write_file(run + "/progress.csv", "step,wall_s,eval_return_mean\n0,0,-1\n");
  write_file(run + "/summary.json", "{\"final_score\": 0, \"steps\": " + std::to_string(steps) +
                                        ", \"wall_s\": " + std::to_string(wall_s) + "}");
}

TEST(ExperimentPlan, LongestFirstScheduleIsTheTextbookOne) {
  // LPT on 2 cores: 5 -> c0, 4 -> c1, 3 -> c1 (7), 3 -> c0 (8), 3 -> c1 (10)
  const auto s = experiment::schedule_longest_first({3, 5, 3, 4, 3}, 2);
  EXPECT_DOUBLE_EQ(s.makespan_s, 10);
  EXPECT_EQ(s.critical_slot, 1);
  EXPECT_EQ(s.slots[0], (std::vector<int>{1, 2}));
  EXPECT_EQ(s.slots[1], (std::vector<int>{3, 0, 4}));
  EXPECT_DOUBLE_EQ(experiment::schedule_longest_first({3, 5, 3, 4, 3}, 8).makespan_s, 5);  // the long pole
  EXPECT_DOUBLE_EQ(experiment::schedule_longest_first({3, 5, 3, 4, 3}, 1).makespan_s, 18);
}

TEST(ExperimentPlan, MeasuredCostsGiveTheWallTimeAndTheCriticalPath) {
  const std::string d = fresh_dir("plan");
  write_file(d + ".json", kSpec);
  // measured: p/a/seed1 100 s, p/b/seed1 400 s, p/a/seed2 200 s; p/b/seed2 half done at 1 s/step
  fake_finished(d + "/runs/p/a/seed1", 600, 100);
  fake_finished(d + "/runs/p/b/seed1", 600, 400);
  fake_finished(d + "/runs/p/a/seed2", 600, 200);
  write_file(d + "/runs/p/b/seed2/progress.csv", "step,wall_s,eval_return_mean\n0,0,-1\n100,100,-1\n200,200,-1\n300,300,-1\n");
  const auto costs = experiment::estimate_costs(experiment::load_spec(d + ".json", {"", d, ""}), d);
  ASSERT_EQ(costs.size(), 4u);
  EXPECT_NEAR(costs[1].total_s, 400, 1e-9);
  EXPECT_EQ(costs[3].source, "measured");
  EXPECT_NEAR(costs[3].rate, 1.0, 1e-12);  // the recent rate: (300 - 200) s / (300 - 200) steps
  EXPECT_NEAR(costs[3].total_s, 600, 1e-9);
  EXPECT_NEAR(costs[3].remaining_s, 300, 1e-9);
  EXPECT_EQ(costs[0].remaining_s, 0);
  // 2 cores: 600 (b2) | 400 (b1) + 200 (a2) = 600, then 100 (a1) -> 700 on core 0
  auto r = run_vild("experiment plan " + d + ".json --cores 2 --out " + d);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("expected wall time of the whole spec: 11m40s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("critical path (core 0, ends last at 11m40s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4 measured"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("what is left in " + d + ": 1 runs"), std::string::npos) << r.output;
  // 4 nodes x 2 cores: the longest run is the wall time
  r = run_vild("experiment plan " + d + ".json --nodes 4 --cores-per-node 2 --out " + d);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("expected wall time of the whole spec: 10m00s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("long pole: p/b/seed2"), std::string::npos) << r.output;
  // nothing measured: the default table; a task x method's measured mean covers its other seeds
  fs::remove_all(d + "/runs/p/b/seed2");
  const auto c2 = experiment::estimate_costs(experiment::load_spec(d + ".json", {"", d, ""}), d);
  EXPECT_EQ(c2[3].source, "task x method");
  EXPECT_NEAR(c2[3].total_s, 400, 1e-9);
  const auto c3 = experiment::estimate_costs(experiment::load_spec(d + ".json", {"", "", ""}), "");
  EXPECT_EQ(c3[0].source, "default (trpo)");
  EXPECT_EQ(c3[1].source, "default (sac)");
  EXPECT_NEAR(c3[1].rate, 1.6e-3, 1e-12);
  r = run_vild("experiment plan " + d + ".json --cores 2 --nodes 2 --cores-per-node 2");
  EXPECT_NE(r.exit_code, 0) << r.output;
  fs::remove_all(d);
  fs::remove(d + ".json");
}

// a running run takes the share of the time its finished twin (same task x method) had spent by
// its step: speeds change over a run (VILD's q_step 10 in the first quarter), which its recent
// rate does not know; `plan --check` plans each finished run from the others
TEST(ExperimentPlan, RunningRunFollowsItsFinishedTwinAndCheckPlansEachFinishedRunFromTheOthers) {
  const std::string d = fresh_dir("plan_profile");
  // kSpec with a third seed: runs p/a/seed1, p/b/seed1, p/a/seed2, p/b/seed2, p/a/seed3, p/b/seed3
  std::string spec3 = kSpec;
  spec3.replace(spec3.find("\"seeds\": [1, 2]"), 15, "\"seeds\": [1, 2, 3]");
  write_file(d + ".json", spec3);
  // p/a/seed1: 0.4 s per step up to step 200, then 0.2 (160 s in all)
  write_file(d + "/runs/p/a/seed1/progress.csv",
             "step,wall_s,eval_return_mean\n0,0,-1\n100,40,-1\n200,80,-1\n300,100,-1\n400,120,-1\n"
             "500,140,-1\n600,160,-1\n");
  write_file(d + "/runs/p/a/seed1/summary.json", R"J({"final_score": 0, "steps": 600, "wall_s": 160})J");
  fake_finished(d + "/runs/p/b/seed1", 600, 400);
  // p/a/seed2 at step 200 after 100 s: half of its twin's time -> 200 s in all (its recent rate,
  // 0.5 s per step, would say 100 + 400 x 0.5 = 300)
  write_file(d + "/runs/p/a/seed2/progress.csv", "step,wall_s,eval_return_mean\n0,0,-1\n100,50,-1\n200,100,-1\n");
  const auto spec = experiment::load_spec(d + ".json", {"", d, ""});
  const auto costs = experiment::estimate_costs(spec, d);
  ASSERT_EQ(costs.size(), 6u);
  EXPECT_EQ(costs[2].run.id, "p/a/seed2");
  EXPECT_EQ(costs[2].source, "measured");
  EXPECT_NEAR(costs[2].total_s, 200, 1e-9);
  EXPECT_NEAR(costs[2].remaining_s, 100, 1e-9);
  EXPECT_NEAR(costs[2].rate, 200.0 / 600, 1e-12);
  // p/a/seed3 takes the mean of seed 1's 160 s and seed 2's 200 s (not of its recent 0.5 s/step)
  EXPECT_EQ(costs[4].run.id, "p/a/seed3");
  EXPECT_EQ(costs[4].source, "task x method");
  EXPECT_NEAR(costs[4].total_s, 180, 1e-9);
  // hidden: p/a/seed1 is costed from p/a/seed2, which has no finished twin left: its recent rate
  const auto hidden = experiment::estimate_costs(spec, d, {"p/a/seed1"});
  EXPECT_EQ(hidden[0].source, "task x method");
  EXPECT_NEAR(hidden[0].total_s, 300, 1e-9);
  EXPECT_NEAR(hidden[0].remaining_s, 300, 1e-9);
  EXPECT_NEAR(hidden[2].total_s, 300, 1e-9);
  auto r = run_vild("experiment plan " + d + ".json --out " + d + " --check --cores 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("plan --check: 2 finished run(s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" 5m00s      2m40s    +88%  task x method"),
            std::string::npos)
      << r.output;
  // p/b (SAC) has no other measured run of its trainer: the default table, 1.6e-3 s x 600 steps
  EXPECT_NE(r.output.find(" 1s      6m40s   -100%  default (sac)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("within 25%: 0 of 2; median error 94%, largest 100% (p/b/seed1)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("these runs on 2 core(s), longest first: planned 5m00s, at their measured costs 6m40s"),
            std::string::npos)
      << r.output;
  r = run_vild("experiment plan " + d + ".json --check --cores 2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("plan --check: give --out DIR"), std::string::npos) << r.output;
  r = run_vild("experiment plan " + d + ".json --out " + d + " --check --only p/b/seed2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("has no finished run that --only 'p/b/seed2' selects"), std::string::npos) << r.output;
  // the same with the running run before its finished twin in the spec's order
  fs::rename(d + "/runs/p/a/seed1", d + "/runs/p/a/twin");
  fs::rename(d + "/runs/p/a/seed2", d + "/runs/p/a/seed1");
  fs::rename(d + "/runs/p/a/twin", d + "/runs/p/a/seed2");
  const auto swapped = experiment::estimate_costs(spec, d);
  EXPECT_NEAR(swapped[0].total_s, 200, 1e-9);
  EXPECT_NEAR(swapped[2].total_s, 160, 1e-9);
  // the recent rate is the last 20 intervals: 30 rows, 1 s per step up to row 9, then 0.5
  std::string rows = "step,wall_s\n";
  for (int i = 0; i < 30; ++i) rows += fmt::format("{},{}\n", 10 * i, i <= 9 ? 10.0 * i : 90 + 5.0 * (i - 9));
  write_file(d + "/runs/p/b/seed2/progress.csv", rows);
  double step = 0, wall = 0, recent = 0;
  ASSERT_TRUE(experiment::last_progress(d + "/runs/p/b/seed2", &step, &wall, &recent));
  EXPECT_DOUBLE_EQ(step, 290);
  EXPECT_DOUBLE_EQ(recent, 0.5);  // rows 9..29 (with row 8 too: 110 s / 210 steps)
  fs::remove_all(d);
  fs::remove(d + ".json");
}

// a run of a method not measured yet costs what the task's measured runs of the same trainer
// cost (the env stepping and the evaluations are the task's), before the default table; --only
// plans the runs `run --only` would select, with costs from every measured run
TEST(ExperimentPlan, OtherMethodsOfTheTaskBeforeTheDefaultTableAndOnlySelects) {
  const std::string d = fresh_dir("plan_task");
  write_file(d + ".json", R"J({
  "name": "three", "seeds": [1, 2], "steps": 600,
  "common_args": {"train": ["--algo", "trpo"]},
  "tasks": [{"id": "p", "env": "Pendulum-v0"}, {"id": "q", "env": "Pendulum-v0"}],
  "methods": [{"id": "a"}, {"id": "b", "args": ["--algo", "sac"]}, {"id": "c", "args": ["--trpo.batch-size", "300"]}]})J");
  fake_finished(d + "/runs/p/a/seed1", 600, 120);  // 0.2 s per step
  const auto costs = experiment::estimate_costs(experiment::load_spec(d + ".json", {"", d, ""}), d);
  // runs in order: seed 1 p/a, p/b, p/c, q/a, q/b, q/c, then seed 2
  ASSERT_EQ(costs.size(), 12u);
  EXPECT_EQ(costs[2].run.id, "p/c/seed1");
  EXPECT_EQ(costs[2].source, "task (trpo, other methods)");
  EXPECT_NEAR(costs[2].rate, 0.2, 1e-12);
  EXPECT_EQ(costs[1].source, "default (sac)");  // another trainer
  EXPECT_EQ(costs[5].source, "default (trpo)");  // another task
  EXPECT_EQ(costs[6].source, "task x method");   // p/a/seed2
  auto r = run_vild("experiment plan " + d + ".json --cores 1 --out " + d + " --only p/c/");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 runs on 1 cores"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("expected wall time of the whole spec: 4m00s"), std::string::npos) << r.output;
  r = run_vild("experiment plan " + d + ".json --cores 1 --only nothing/");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("that --only 'nothing/' selects"), std::string::npos) << r.output;
  fs::remove_all(d);
  fs::remove(d + ".json");
}

TEST(ExperimentRunOne, RunsTheIndexedRunSkipsItWhenFinishedAndRespectsItsLock) {
  const std::string d = fresh_dir("one");
  write_file(d + ".json", kSpec);
  auto r = run_vild("experiment run " + d + ".json --out " + d + " --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("  2 p/a/seed2"), std::string::npos) << r.output;  // the index run-one takes
  r = run_vild("experiment run-one " + d + ".json --out " + d + " --index 4");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("has runs 0..3, got 4"), std::string::npos) << r.output;
  // another process holds run 2's lock: nothing runs, exit 75
  make_dirs(d + "/locks");
  const int fd = open((d + "/locks/2.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX), 0);
  r = run_vild("experiment run-one " + d + ".json --out " + d + " --index 2");
  EXPECT_EQ(r.exit_code, 75) << r.output;
  EXPECT_NE(r.output.find("another process is running it"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d + "/runs/p/a/seed2/run.log"));
  close(fd);
  // a local runner holding the directory: run-one refuses
  {
    const int lfd = open((d + "/runner.lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_EQ(flock(lfd, LOCK_EX), 0);
    r = run_vild("experiment run-one " + d + ".json --out " + d + " --index 2");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.output.find("a local `vild experiment run` is using"), std::string::npos) << r.output;
    close(lfd);
  }
  r = run_vild("experiment run-one " + d + ".json --out " + d + " --index 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[2] p/a/seed2: start"), std::string::npos) << r.output;
  EXPECT_EQ(experiment::run_state(d + "/runs/p/a/seed2"), experiment::RunState::kFinished);
  EXPECT_EQ(experiment::run_state(d + "/runs/p/a/seed1"), experiment::RunState::kNew);
  const Json att = read_json_file(d + "/runs/p/a/seed2/attempt.json");
  EXPECT_EQ(att.at("status").get<std::string>(), "done");
  EXPECT_EQ(att.at("index").get<int64_t>(), 2);
  r = run_vild("experiment run-one " + d + ".json --out " + d + " --index 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("finished earlier (skip)"), std::string::npos) << r.output;
  fs::remove_all(d);
  fs::remove(d + ".json");
}

TEST(ExperimentStatus, FailedAndLostAttemptsAreFailedAndOnlyFailedSelectsThem) {
  const std::string d = fresh_dir("status");
  write_file(d + ".json", kSpec);
  write_file(d + "/spec.json", read_file(d + ".json"));
  fake_finished(d + "/runs/p/a/seed1", 600, 10);
  // p/b/seed1: its run-one died (a pid that is not alive on this host): failed, not running
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  write_file(d + "/runs/p/b/seed1/attempt.json",
             std::string(R"J({"status": "running", "pid": 999999999, "host": ")J") + host + "\"}");
  write_file(d + "/runs/p/b/seed1/run.log", "== start\nstep 200 of 600\n");
  // p/a/seed2: a recorded failure with its log
  write_file(d + "/runs/p/a/seed2/attempt.json", R"J({"status": "failed", "note": "exit code 3"})J");
  write_file(d + "/runs/p/a/seed2/run.log", "== start\nerror: the thing that went wrong\n");
  auto r = run_vild("experiment status " + d);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 runs: 1 done, 0 running, 0 queued, 2 failed, 0 stopped, 1 not started"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("p/b/seed1 (its process is gone"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("p/a/seed2 (exit code 3)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error: the thing that went wrong"), std::string::npos) << r.output;
  // --only failed: exactly those two (the array of their indices), the finished one never
  r = run_vild("experiment run " + d + ".json --out " + d + " --backend slurm --only failed --max-parallel 3 "
               "--partition gpu --time-limit 01:00:00 --cpus-per-run 2 --sbatch-arg=--account=abc --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("sbatch --parsable --array=1-2%3 --account=abc " + d + "/slurm/four.sbatch"),
            std::string::npos) << r.output;
  for (const char* line : {"#SBATCH --partition=gpu", "#SBATCH --time=01:00:00", "#SBATCH --cpus-per-task=2",
                           "--threads-per-run 2", "experiment run-one"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  r = run_vild("experiment run " + d + ".json --out " + d + " --only failed --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("p/b/seed1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("p/a/seed2"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("p/a/seed1"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("p/b/seed2"), std::string::npos) << r.output;
  // all but the finished one: 1-3
  r = run_vild("experiment run " + d + ".json --out " + d + " --backend slurm --dry-run");
  EXPECT_NE(r.output.find("--array=1-3 "), std::string::npos) << r.output;
  // --backend mpi outside mpirun says how to start it
  r = run_vild("experiment run " + d + ".json --out " + d + " --backend mpi");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("mpirun -n R"), std::string::npos) << r.output;
  fs::remove_all(d);
  fs::remove(d + ".json");
}

}  // namespace
}  // namespace vild
