// `vild experiment run|report|status`: specs, the runner end to end (interrupted and resumed),
// and the report's statistics against hand-computed values
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/scoped_env.h"
#include "tests/tools/test_util.h"
#include "tools/experiment/learning_speed.h"
#include "tools/experiment/reference.h"
#include "tools/experiment/run_files.h"
#include "tools/experiment/runner.h"
#include "tools/experiment/spec.h"
#include "vild/error.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const std::string kSpecDir = std::string(VILD_BUILD_DIR) + "/../tools/experiments";

std::string fresh_dir(const std::string& name) { return test::fresh_dir("exp", name); }

void write_file(const std::string& path, const std::string& text) { test::write_text(path, text); }

std::string read_file(const std::string& path) { return test::read_text(path); }

bool has_matplotlib() {
  return test::run_shell("(/usr/bin/python3 -c 'import matplotlib' || python3 -c 'import matplotlib') "
                         ">/dev/null 2>&1").exit_code == 0;
}

// processes whose command line mentions `needle` (the runner's children of one test directory)
int processes_mentioning(const std::string& needle) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos || std::stoi(name) == ::getpid()) continue;
    std::string cmd = read_file(e.path().string() + "/cmdline");
    for (auto& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(needle) != std::string::npos && cmd.find("experiment") == std::string::npos) ++n;
  }
  return n;
}

// ---------------------------------------------------------------- specs

TEST(ExperimentSpec, ExpandsRunsSeedMajorWithDataDrivenArguments) {
  const Json j = Json::parse(R"J({
    "name": "t", "seeds": [1, 2], "steps": 100, "levels": [0.01, 0.5],
    "common_args": {"train": ["--quiet", "--eval-every", 10], "bc": ["--torch-threads", "1"]},
    "tasks": [{"id": "n", "env": "Pendulum-v0", "noise": "normal",
               "demos": {"dir": "${data}/${env}", "pattern": "${env}_TRAJ-N1000_${noise}${level}.h5"}}],
    "methods": [{"id": "vild", "name": "VILD (IS)", "args": ["--method", "vild", "--demos", "${demos}", "--x", "${seed}"]},
                {"id": "bc", "command": "bc", "steps": 7, "args": ["--method", "bc"]}]})J");
  const auto spec = experiment::parse_spec(j, {"/data", "/out", "/spec"});
  ASSERT_EQ(spec.tasks.size(), 1u);
  EXPECT_EQ(spec.tasks[0].demos, (std::vector<std::string>{"/data/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.01.h5",
                                                           "/data/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.50.h5"}));
  // normal noise of std sigma_k: the true covariance is sigma_k^2
  ASSERT_EQ(spec.tasks[0].cov_true.size(), 2u);
  EXPECT_NEAR(spec.tasks[0].cov_true[1], 0.25, 1e-12);
  const auto runs = experiment::expand_runs(spec, "/out");
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].id, "n/vild/seed1");
  EXPECT_EQ(runs[1].id, "n/bc/seed1");
  EXPECT_EQ(runs[2].id, "n/vild/seed2");
  EXPECT_EQ(runs[0].dir, "/out/runs/n/vild/seed1");
  EXPECT_EQ(runs[0].start_args,
            (std::vector<std::string>{"train", "--env", "Pendulum-v0", "--steps", "100", "--seed", "1", "--out",
                                      "/out/runs/n/vild/seed1", "--quiet", "--eval-every", "10", "--method", "vild",
                                      "--demos", "/data/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.01.h5",
                                      "/data/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.50.h5", "--x", "1"}));
  EXPECT_EQ(runs[0].resume_args[7], "--resume");
  EXPECT_EQ(runs[0].resume_args[8], "/out/runs/n/vild/seed1");
  EXPECT_EQ(runs[1].steps, 7);
  EXPECT_EQ(runs[1].start_args[0], "bc");
  EXPECT_EQ(runs[1].start_args[9], "--torch-threads");
}

TEST(ExperimentSpec, ArgValueTakesTheLastOfEitherForm) {
  using vild::experiment::arg_value;
  const std::vector<std::string> a = {"train",        "--algo",     "sac",
                                      "--env=Ant-v2", "--algo=ppo", "--is"};
  EXPECT_EQ(arg_value(a, "--algo"), "ppo");
  EXPECT_EQ(arg_value(a, "--env"), "Ant-v2");
  EXPECT_EQ(arg_value(a, "--is"), "");      // no value after it
  EXPECT_EQ(arg_value(a, "--method"), "");  // absent
  EXPECT_EQ(arg_value({"train", "--algo=ppo", "--algo", "trpo"}, "--algo"), "trpo");
  EXPECT_EQ(arg_value({"train", "--algorithm", "x"}, "--algo"), "");
}

TEST(ExperimentSpec, RejectsMistakesClearly) {
  auto parse = [](const std::string& text) { return experiment::parse_spec(Json::parse(text), {"/d", "/o", "/s"}); };
  const std::string ok_tail = R"J("tasks": [{"id": "a", "env": "Pendulum-v0"}], "methods": [{"id": "m"}])J";
  try {
    parse(R"J({"name": "t", "seeds": [1], "steps": 1, "stpes": 3, )J" + ok_tail + "}");
    FAIL() << "no error for an unknown key";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'stpes'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse(R"J({"name": "t", "seeds": [], "steps": 1, )J" + ok_tail + "}"), Error);
  EXPECT_THROW(parse(R"J({"name": "t/x", "seeds": [1], "steps": 1, )J" + ok_tail + "}"), Error);
  EXPECT_THROW(parse(R"J({"name": "t", "seeds": [1], "steps": 1, "tasks": [{"id": "a", "env": "E"}],
                         "methods": [{"id": "m", "command": "eval"}]})J"),
               Error);
  // ${demos} without data, and an unknown variable
  EXPECT_THROW(experiment::expand_runs(parse(R"J({"name": "t", "seeds": [1], "steps": 1, "tasks": [{"id": "a", "env": "E"}],
                         "methods": [{"id": "m", "args": ["--demos", "${demos}"]}]})J"), "/o"),
               Error);
  EXPECT_THROW(experiment::expand_runs(parse(R"J({"name": "t", "seeds": [1], "steps": 1, "tasks": [{"id": "a", "env": "E"}],
                         "methods": [{"id": "m", "args": ["${nope}"]}]})J"), "/o"),
               Error);
}

TEST(ExperimentSpec, EveryRepositorySpecParses) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kSpecDir)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    const auto spec = experiment::load_spec(e.path().string(), {"/data", "/out", ""});
    EXPECT_EQ(spec.name + ".json", e.path().filename().string());
    const auto runs = experiment::expand_runs(spec, "/out");
    EXPECT_EQ(runs.size(), spec.tasks.size() * spec.methods.size() * spec.seeds.size());
    ++n;
  }
  EXPECT_GE(n, 10);  // the paper's figures/tables, tiny and quickstart
}

// with no --data: $VILD_DATA, else datasets/vild/TRAJ_h5 of the shared folder ($VILD_SHARED_DIR
// here); the reference curves: $VILD_REFERENCE, else its reference_results (when it exists)
TEST(ExperimentSpec, DefaultDataAndReferenceComeFromTheSharedFolder) {
  const std::string shared = fresh_dir("shared_default");
  test::ScopedEnv env("VILD_SHARED_DIR", shared);
  const Json j = Json::parse(R"J({"name": "t", "seeds": [1], "steps": 100, "levels": [0.01],
    "tasks": [{"id": "n", "env": "Pendulum-v0", "noise": "normal",
               "demos": {"dir": "${data}/${env}", "pattern": "${env}_TRAJ-N1000_${noise}${level}.h5"}}],
    "methods": [{"id": "vild", "args": ["--demos", "${demos}"]}]})J");
  const std::string file = "/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.01.h5";
  {
    test::ScopedEnv data("VILD_DATA", std::nullopt);
    EXPECT_EQ(experiment::parse_spec(j, {"", "/out", "/spec"}).tasks.at(0).demos.at(0),
              shared + "/datasets/vild/TRAJ_h5" + file);
    EXPECT_EQ(experiment::parse_spec(j, {"/given", "/out", "/spec"}).tasks.at(0).demos.at(0), "/given" + file);
  }
  {
    test::ScopedEnv data("VILD_DATA", "/from/env");
    EXPECT_EQ(experiment::parse_spec(j, {"", "/out", "/spec"}).tasks.at(0).demos.at(0), "/from/env" + file);
  }
  test::ScopedEnv ref("VILD_REFERENCE", std::nullopt);
  EXPECT_EQ(experiment::default_reference_dir(), "");  // no reference_results in it yet
  fs::create_directories(shared + "/reference_results");
  EXPECT_EQ(experiment::default_reference_dir(), shared + "/reference_results");
}

// `vild experiment run ant --out ant` twice from one folder: the second run's `ant` is the
// experiment directory the first made, and must still name tools/experiments/ant.json
TEST(ExperimentSpec, AFolderNamedLikeASpecDoesNotShadowIt) {
  const std::string dir = fresh_dir("spec_shadow");
  fs::create_directories(dir + "/tiny/runs");
  const fs::path before = fs::current_path();
  fs::current_path(dir);
  std::string resolved, error;
  try {
    const auto spec = experiment::load_spec("tiny", {"/data", "/out", ""}, &resolved);
    EXPECT_EQ(spec.name, "tiny");
  } catch (const Error& e) {
    error = e.what();
  }
  // a folder given as a path is refused as a folder, with the fix
  try {
    experiment::load_spec("./tiny", {"/data", "/out", ""});
    error += "| no error for a folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, expected a spec file"), std::string::npos)
        << e.what();
  }
  fs::current_path(before);
  EXPECT_EQ(error, "");
  EXPECT_NE(resolved.find("tools/experiments/tiny.json"), std::string::npos) << resolved;
}

// ---------------------------------------------------------------- report statistics

// a fake finished run: progress.csv rows (step, eval_return_mean[, extra columns]) and a summary
void fake_run(const std::string& dir, const std::vector<std::string>& extra_cols,
              const std::vector<std::vector<double>>& rows) {
  std::string csv = "step,wall_s,eval_return_mean,eval_return_se";
  for (const auto& c : extra_cols) csv += "," + c;
  csv += "\n";
  for (const auto& r : rows) {
    csv += std::to_string(static_cast<int>(r[0])) + ",1.0";
    for (size_t i = 1; i < r.size(); ++i) {
      csv += "," + (std::isnan(r[i]) ? std::string() : std::to_string(r[i]));
      if (i == 1) csv += ",0";
    }
    csv += "\n";
  }
  write_file(dir + "/progress.csv", csv);
  write_file(dir + "/summary.json", R"J({"final_score": 0, "steps": 300, "wall_s": 1})J");
}

TEST(ExperimentReport, StatisticsMatchHandComputedValues) {
  const std::string d = fresh_dir("stats");
  write_file(d + "/spec.json", R"J({
    "name": "stats", "seeds": [1, 2, 3], "steps": 300, "final_window": 2, "levels": [0.01, 0.05, 0.1],
    "tasks": [{"id": "t", "name": "Task T", "env": "Pendulum-v0", "noise": "normal"}],
    "methods": [{"id": "a", "name": "Method A"}, {"id": "b", "name": "Method B"}, {"id": "c", "name": "Method C"},
                {"id": "d", "name": "Method D"}]})J");
  // final score per seed = mean of the last 2 evaluations (the first rows must not count)
  // A: (100+110)/2=105, (90+100)/2=95, (120+130)/2=125 -> mean 108.333, s.e. np.std/sqrt(3) = 7.2008
  // B: 40, 50, 45 -> 45 +- 2.3570;  C: 100, 118, 112 -> 110 +- 4.3205 (the best)
  // t-tests vs C (scipy.stats.ttest_ind): A p = 0.8791221782400538 (bold), B p = 0.00041938344955858784
  const std::vector<std::vector<double>> a = {{100, 110}, {90, 100}, {120, 130}};
  const std::vector<std::vector<double>> b_ctx0 = {{10, 20}, {80, 90}, {30, 30}}, b_ctx1 = {{60, 70}, {0, 0}, {50, 40}};
  const std::vector<std::vector<double>> b = {{35, 45}, {50, 50}, {40, 50}}, c = {{95, 105}, {120, 116}, {110, 114}};
  // A's covariance estimates (last row) vs the truth 1e-4, 2.5e-3, 1e-2: Spearman 1, 0.5, 1 -> 0.8333
  const std::vector<std::vector<double>> cov = {{0.02, 0.03, 0.5}, {0.04, 0.03, 0.3}, {0.03, 0.06, 0.4}};
  for (int s = 0; s < 3; ++s) {
    const std::string seed = "/seed" + std::to_string(s + 1);
    fake_run(d + "/runs/t/a" + seed, {"cov_k0", "cov_k1", "cov_k2"},
             {{0, -1000, 1, 1, 1}, {100, -500, 1, 1, 1}, {200, a[s][0], 1, 1, 1},
              {300, a[s][1], cov[s][0], cov[s][1], cov[s][2]}});
    // B is InfoGAIL-like: per-context returns; best context per seed: 65, 85, 45 -> 65 +- 9.4281
    fake_run(d + "/runs/t/b" + seed, {"ctx_return_c0", "ctx_return_c1"},
             {{0, -900, -900, -900}, {100, -800, -800, -800}, {200, b[s][0], b_ctx0[s][0], b_ctx1[s][0]},
              {300, b[s][1], b_ctx0[s][1], b_ctx1[s][1]}});
    fake_run(d + "/runs/t/c" + seed, {}, {{0, -700}, {100, -600}, {200, c[s][0]}, {300, c[s][1]}});
  }
  // D: one finished seed only, and an unfinished one (not scored by default)
  fake_run(d + "/runs/t/d/seed1", {}, {{0, 1}, {100, 2}, {200, 3}, {300, 4}});
  write_file(d + "/runs/t/d/seed2/progress.csv", "step,wall_s,eval_return_mean\n0,1,500\n");

  const auto r = run_vild("experiment report " + d + " --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto csv = experiment::read_csv(d + "/report/results.csv");
  ASSERT_EQ(csv.rows.size(), 4u) << read_file(d + "/report/results.csv");
  const auto col = [&](const std::string& name, size_t row) { return csv.rows[row][csv.col(name)]; };
  EXPECT_NEAR(col("final_mean", 0), 108.33333333333333, 1e-9);
  EXPECT_NEAR(col("final_se", 0), 7.200822998230957, 1e-9);
  EXPECT_NEAR(col("p_vs_best", 0), 0.8791221782400538, 1e-9);
  EXPECT_EQ(col("bold", 0), 1);
  EXPECT_EQ(col("best", 0), 0);
  EXPECT_NEAR(col("final_mean", 1), 45.0, 1e-9);
  EXPECT_NEAR(col("final_se", 1), 2.3570226039551585, 1e-9);
  EXPECT_NEAR(col("p_vs_best", 1), 0.00041938344955858784, 1e-12);
  EXPECT_EQ(col("bold", 1), 0);
  EXPECT_NEAR(col("best_context_mean", 1), 65.0, 1e-9);
  EXPECT_NEAR(col("best_context_se", 1), 9.428090415820634, 1e-9);
  EXPECT_NEAR(col("final_mean", 2), 110.0, 1e-9);
  EXPECT_NEAR(col("final_se", 2), 4.320493798938574, 1e-9);
  EXPECT_EQ(col("best", 2), 1);
  EXPECT_EQ(col("seeds_scored", 3), 1);  // D: one seed; a t-test needs two
  EXPECT_NEAR(col("final_mean", 3), 3.5, 1e-9);
  EXPECT_TRUE(std::isnan(col("p_vs_best", 3)));

  const auto cv = experiment::read_csv(d + "/report/covariance.csv");
  ASSERT_EQ(cv.rows.size(), 3u);
  EXPECT_NEAR(cv.rows[0][cv.col("cov_true")], 1e-4, 1e-12);
  EXPECT_NEAR(cv.rows[0][cv.col("estimate_mean")], 0.03, 1e-9);
  EXPECT_NEAR(cv.rows[0][cv.col("estimate_se")], 0.0047140452079103175, 1e-9);
  EXPECT_NEAR(cv.rows[2][cv.col("estimate_mean")], 0.4, 1e-9);
  EXPECT_NEAR(cv.rows[0][cv.col("spearman_mean")], (1.0 + 0.5 + 1.0) / 3, 1e-9);

  // curves: the mean over seeds at every step; D's unfinished seed still draws its curve
  const auto cu = experiment::read_csv(d + "/report/curves.csv");
  bool found = false;
  for (const auto& row : cu.rows)
    if (row[cu.col("step")] == 300 && row[cu.col("n")] == 3 && std::fabs(row[cu.col("mean")] - (110 + 100 + 130) / 3.0) < 1e-9)
      found = true;
  EXPECT_TRUE(found) << read_file(d + "/report/curves.csv");

  // the paper's table format: a row per task, a column per method (+ InfoGAIL's best context)
  const std::string md = read_file(d + "/report/results.md");
  EXPECT_NE(md.find("| task / data | Method A | Method B mean / best context | Method C | Method D |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| Task T | **108 ± 7.2** | 45.0 ± 2.4 / 65.0 ± 9.4 | **110 ± 4.3** | 3.5 (1/3 seeds) |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("Spearman rank correlation with the true covariance 0.833"), std::string::npos) << md;

  // --include-unfinished scores D's second seed on its evaluations so far: (3.5 + 500) / 2
  ASSERT_EQ(run_vild("experiment report " + d + " --no-plots --include-unfinished --out " + d + "/rep2").exit_code, 0);
  const auto csv2 = experiment::read_csv(d + "/rep2/results.csv");
  EXPECT_NEAR(csv2.rows[3][csv2.col("final_mean")], (3.5 + 500) / 2, 1e-9);
  fs::remove_all(d);
}

// the authors' runs of a cell beside ours (--reference): their folder by method and algo, VILD's
// alp2.00 (IS) / alp0.00 (w/o IS), the task's dataset only, scored with the spec's window; the
// distance in units of the combined standard error
TEST(ExperimentReport, AuthorsRunsBesideOursWithHandComputedDistance) {
  const std::string d = fresh_dir("ref");
  const std::string ref = d + "/reference";
  // rows of step, r_avg (and VILD's cov_k0, cov_k1: 0.1 * row, 0.2 * row, then `cov_scale` in the last)
  const auto ref_file = [&](const std::string& folder, const std::string& name, const std::vector<double>& r_avg,
                            double cov_scale = 0) {
    std::string csv = std::string("step,t_g,r_avg,r_se") + (cov_scale > 0 ? ",cov_k0,cov_k1" : "") + "\n";
    for (size_t i = 0; i < r_avg.size(); ++i) {
      const double f = i + 1 == r_avg.size() ? cov_scale : static_cast<double>(i);
      csv += std::to_string(100 * i) + ",0.0," + std::to_string(r_avg[i]) + ",1.0" +
             (cov_scale > 0 ? "," + std::to_string(0.1 * f) + "," + std::to_string(0.2 * f) : "") + "\n";
    }
    const std::string path = ref + "/" + folder + "/Pendulum-v0/" + name + ".csv";
    write_file(path, csv);
    ASSERT_EQ(test::run_shell("gzip -f '" + path + "'").exit_code, 0);
  };
  const std::string vild = "Pendulum-v0-traj_type7_N1000-VILD_TRPO_BCE-100-100-relu_ec0.00010_gp0.000_cr0_neg_";
  // VILD (IS): seeds 1 and 2 score (10+20)/2 = 15 and (30+50)/2 = 40 -> 27.5 +- np.std/sqrt(2) = 8.8388
  // and their final covariances (0.1, 0.2) and (0.3, 0.6) -> 0.2 +- 0.070711 and 0.4 +- 0.141421
  ref_file("VILD_TRPO_BCE", vild + "alp2.00_qs10_wm1_wr0_s1", {-500, 10, 20}, 1.0);
  ref_file("VILD_TRPO_BCE", vild + "alp2.00_qs10_wm1_wr0_s2", {-500, 30, 50}, 3.0);
  // VILD (w/o IS): 5 and 7 -> 6 +- 0.70711
  ref_file("VILD_TRPO_BCE", vild + "alp0.00_qs10_wm1_wr0_s1", {5, 5, 5});
  ref_file("VILD_TRPO_BCE", vild + "alp0.00_qs10_wm1_wr0_s2", {7, 7, 7});
  // other data: SDNTN, and the single expert's N10000 set (never a normal-noise cell)
  ref_file("VILD_TRPO_BCE", "Pendulum-v0-traj_type7_N1000_SDNTN-VILD_TRPO_BCE-100-100-relu_alp2.00_s3",
           {1e6, 1e6});
  ref_file("VILD_TRPO_BCE", "Pendulum-v0-traj_type0_N10000-VILD_TRPO_BCE-100-100-relu_alp2.00_s4", {1e6});
  // GAIL under PPO: the spec's algo is TRPO, so no reference
  ref_file("GAIL_PPO", "Pendulum-v0-traj_type7_N1000-GAIL_PPO-100-100-relu_s1", {1e6, 1e6});
  write_file(d + "/spec.json", R"J({
    "name": "ref", "seeds": [1, 2], "steps": 300, "final_window": 2,
    "common_args": {"train": ["--algo", "trpo"]},
    "tasks": [{"id": "t", "name": "Task T", "env": "Pendulum-v0", "noise": "normal"}],
    "methods": [{"id": "vild_is", "name": "VILD (IS)", "args": ["--method", "vild", "--is", "truncated"]},
                {"id": "vild_nois", "name": "VILD (w/o IS)", "args": ["--method", "vild", "--is", "none"]},
                {"id": "gail", "name": "GAIL", "args": ["--method", "gail"]},
                {"id": "uid", "name": "UID", "args": ["--method", "uid"]}]})J");
  // ours: VILD (IS) 30 and 20 -> 25 +- 3.5355; VILD (w/o IS) one seed, 1; GAIL and UID 0
  fake_run(d + "/runs/t/vild_is/seed1", {"cov_k0", "cov_k1"}, {{0, -900, 1, 1}, {100, 30, 1, 1}, {200, 30, 0.5, 1}});
  fake_run(d + "/runs/t/vild_is/seed2", {"cov_k0", "cov_k1"}, {{0, -900, 1, 1}, {100, 20, 1, 1}, {200, 20, 0.5, 1}});
  fake_run(d + "/runs/t/vild_nois/seed1", {}, {{0, -900}, {100, 1}, {200, 1}});
  for (const std::string m : {"gail", "uid"}) fake_run(d + "/runs/t/" + m + "/seed1", {}, {{0, 0}, {100, 0}});

  auto r = run_vild("experiment report " + d + " --no-plots --reference " + ref);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto csv = experiment::read_csv(d + "/report/results.csv");
  ASSERT_EQ(csv.rows.size(), 4u);
  const auto col = [&](const std::string& name, size_t row) { return csv.rows[row][csv.col(name)]; };
  EXPECT_EQ(col("ref_n", 0), 2);
  EXPECT_NEAR(col("ref_mean", 0), 27.5, 1e-9);
  EXPECT_NEAR(col("ref_se", 0), 8.838834764831844, 1e-9);
  // (25 - 27.5) / sqrt(3.5355^2 + 8.8388^2)
  EXPECT_NEAR(col("diff_in_se", 0), -2.5 / std::sqrt(12.5 + 78.125), 1e-9);
  EXPECT_EQ(col("ref_n", 1), 2);
  EXPECT_NEAR(col("ref_mean", 1), 6.0, 1e-9);
  EXPECT_NEAR(col("diff_in_se", 1), (1.0 - 6.0) / 0.7071067811865476, 1e-9);  // one seed: s.e. 0
  EXPECT_NE(read_file(d + "/report/results.csv").find(
                "VILD_TRPO_BCE/Pendulum-v0/Pendulum-v0-traj_type7_N*-VILD_TRPO_BCE-*_alp0.00_*_s*.csv.gz"),
            std::string::npos);
  EXPECT_EQ(col("ref_n", 2), 0);  // GAIL: theirs is PPO
  EXPECT_EQ(col("ref_n", 3), 0);  // UID: not the authors' method
  const std::string md = read_file(d + "/report/results.md");
  EXPECT_NE(md.find("| Task T | VILD (IS) | 25.0 ± 3.5 | 2 | 27.5 ± 8.8 | 2 | -2.5 | -0.3 |  |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| Task T | VILD (w/o IS) | 1.0 | 1 | 6.0 ± 0.707 | 2 | -5.0 | -7.1 | *below band* |"),
            std::string::npos)
      << md;
  // their mean curve: at step 200, VILD (IS) (20 + 50) / 2 over 2 seeds
  const auto rc = experiment::read_csv(d + "/report/reference_curves.csv");
  bool found = false;
  for (const auto& row : rc.rows)
    found = found || (row[rc.col("step")] == 200 && row[rc.col("n")] == 2 && row[rc.col("mean")] == 35);
  EXPECT_TRUE(found) << read_file(d + "/report/reference_curves.csv");

  // their final covariance estimates beside ours
  const auto cv = experiment::read_csv(d + "/report/covariance.csv");
  ASSERT_EQ(cv.rows.size(), 2u) << read_file(d + "/report/covariance.csv");
  EXPECT_EQ(cv.rows[1][cv.col("ref_n")], 2);
  EXPECT_NEAR(cv.rows[0][cv.col("ref_estimate_mean")], 0.2, 1e-9);
  EXPECT_NEAR(cv.rows[0][cv.col("ref_estimate_se")], 0.1 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(cv.rows[1][cv.col("ref_estimate_mean")], 0.4, 1e-9);
  EXPECT_NE(md.find("| 1 | – | unknown | 1 ± 0 | 0.4 ± 0.14 |"), std::string::npos) << md;

  // learning speed, window 1: their start -500, half-way to 27.5 at -236.25; every run is there at
  // step 100 (p 1); VILD (w/o IS) has no half-way point (their final 6 is their start)
  ASSERT_EQ(run_vild("experiment report " + d + " --no-plots --speed-window 1 --out " + d + "/rep1 --reference " +
                     ref)
                .exit_code,
            0);
  const std::string md1 = read_file(d + "/rep1/results.md");
  EXPECT_NE(md1.find("| Task T | VILD (IS) | -500 → -236 | s1: 100, s2: 100 | 100 | s1: 100, s2: 100 | 100 | 1 |"),
            std::string::npos)
      << md1;
  EXPECT_EQ(md1.find("| Task T | VILD (w/o IS) | 6.0 →"), std::string::npos) << md1;
  const auto csv1 = experiment::read_csv(d + "/rep1/results.csv");
  EXPECT_NEAR(csv1.rows[0][csv1.col("speed_level")], -236.25, 1e-9);
  EXPECT_TRUE(std::isnan(csv1.rows[1][csv1.col("speed_level")]));

  // --no-reference leaves them out; a --reference that is not a directory is an error
  ASSERT_EQ(run_vild("experiment report " + d + " --no-plots --no-reference --out " + d + "/rep2").exit_code, 0);
  EXPECT_EQ(read_file(d + "/rep2/results.md").find("Against the authors"), std::string::npos);
  r = run_vild("experiment report " + d + " --no-plots --reference " + d + "/nope");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("is not a directory"), std::string::npos) << r.output;

  // the layout of the repository's results/<spec>/<task>/<method>/seed<S>/ (no runs/ folder)
  // gives the same report
  const std::string flat = d + "/flat";
  fs::create_directories(flat);
  fs::copy_file(d + "/spec.json", flat + "/spec.json");
  fs::rename(d + "/runs/t", flat + "/t");
  ASSERT_EQ(run_vild("experiment report " + flat + " --no-plots --reference " + ref).exit_code, 0);
  EXPECT_EQ(read_file(flat + "/report/results.csv"), read_file(d + "/report/results.csv"));
  fs::remove_all(d);
}

// ---------------------------------------------------------------- the runner end to end

TEST(ExperimentRun, TinySpecRunsIsInterruptedResumesAndReports) {
  const std::string d = fresh_dir("tiny");
  const std::string spec = kSpecDir + "/tiny.json";
  // dry run: every run is new
  auto r = run_vild("experiment run " + spec + " --out " + d + " --jobs 2 --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pendulum/sac/seed2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d));
  EXPECT_EQ(r.output.find("--threads 2"), std::string::npos) << r.output;  // 2 jobs: one each
  r = run_vild("experiment run " + spec + " --out " + d + " --jobs 1 --threads-per-run 2 --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--threads 2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d));

  // start the runner, stop it (SIGTERM) once a SAC run has a checkpoint and no summary yet
  const std::string vild = std::string(VILD_BUILD_DIR) + "/vild";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string log = d + ".runner1.log";
    if (!freopen(log.c_str(), "w", stdout)) _exit(126);
    dup2(fileno(stdout), STDERR_FILENO);
    execl(vild.c_str(), vild.c_str(), "experiment", "run", spec.c_str(), "--out", d.c_str(), "--jobs", "2",
          "--plain", "--status-every", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  bool interrupted_one = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (std::chrono::steady_clock::now() < deadline && !interrupted_one) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    for (const char* s : {"seed1", "seed2"}) {
      const std::string run = d + "/runs/pendulum/sac/" + s;
      if (experiment::run_state(run) != experiment::RunState::kInterrupted) continue;
      double step = 0, wall = 0;
      if (experiment::last_progress(run, &step, &wall) && step >= 1000 && step <= 2250) interrupted_one = true;
    }
  }
  ASSERT_TRUE(interrupted_one) << "no SAC run reached a checkpoint in time:\n" << read_file(d + ".runner1.log");
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const std::string log1 = read_file(d + ".runner1.log");
  ASSERT_TRUE(WIFEXITED(status)) << log1;
  EXPECT_EQ(WEXITSTATUS(status), 130) << log1;
  EXPECT_NE(log1.find("stopping (SIGTERM)"), std::string::npos) << log1;
  EXPECT_EQ(processes_mentioning(d + "/runs/"), 0) << "the runner left children behind";
  const Json state = read_json_file(d + "/state.json");
  EXPECT_FALSE(state.at("active").get<bool>());
  EXPECT_EQ(state.at("running").get<int64_t>(), 0);
  int left = 0;
  for (const auto& run : state.at("runs")) left += run.at("status").get<std::string>() != "done";
  EXPECT_GE(left, 1);
  r = run_vild("experiment status " + d);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("runner not running"), std::string::npos) << r.output;

  // the same command again: finished runs are skipped, the interrupted one is resumed
  r = run_vild("experiment run " + spec + " --out " + d + " --jobs 2 --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("to resume"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resume pendulum/sac/seed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4/4 done"), std::string::npos) << r.output;
  for (const char* m : {"trpo", "sac"})
    for (const char* s : {"seed1", "seed2"}) {
      const std::string run = d + "/runs/pendulum/" + m + "/" + s;
      SCOPED_TRACE(run);
      ASSERT_EQ(experiment::run_state(run), experiment::RunState::kFinished);
      const auto steps = experiment::read_csv(run + "/progress.csv").column("step");
      ASSERT_EQ(steps.size(), 13u);  // 0, 250, ..., 3000: no row lost or repeated by the resume
      for (size_t i = 0; i < steps.size(); ++i) EXPECT_EQ(steps[i], 250.0 * i);
    }
  // a third time: nothing to do
  r = run_vild("experiment run " + spec + " --out " + d + " --jobs 2 --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(4 finished earlier, 0 to resume, 0 new)"), std::string::npos) << r.output;

  // the report: rows, columns and figure files
  r = run_vild("experiment report " + d);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = read_file(d + "/report/results.md");
  EXPECT_NE(md.find("| task / data | TRPO | SAC |"), std::string::npos) << md;
  EXPECT_NE(md.find("| Pendulum (RL) |"), std::string::npos) << md;
  EXPECT_NE(md.find("Runs finished: 4 of 4"), std::string::npos) << md;
  const auto csv = experiment::read_csv(d + "/report/results.csv");
  ASSERT_EQ(csv.rows.size(), 2u);
  for (const char* c : {"task", "method", "seeds_scored", "final_mean", "final_se", "p_vs_best", "best", "bold"})
    EXPECT_GE(csv.col(c), 0) << c;
  for (const auto& row : csv.rows) {
    EXPECT_EQ(row[csv.col("seeds_scored")], 2);
    EXPECT_TRUE(std::isfinite(row[csv.col("final_mean")]));
    EXPECT_GT(row[csv.col("final_mean")], -2000);  // Pendulum returns lie in about [-1900, 0]
    EXPECT_LT(row[csv.col("final_mean")], 0);
  }
  if (has_matplotlib()) {
    for (const char* ext : {".png", ".svg"})
      EXPECT_TRUE(fs::exists(d + "/report/figures/curves_pendulum" + ext)) << r.output;
    EXPECT_NE(md.find("![curves_pendulum.png](figures/curves_pendulum.png)"), std::string::npos) << md;
  } else {
    EXPECT_NE(r.output.find("figures skipped"), std::string::npos) << r.output;
  }
  // what the repository keeps (tools/collect_results.sh: the three files per run, no checkpoints)
  // reports the same
  const std::string kept = d + ".kept";
  fs::remove_all(kept);
  ASSERT_EQ(test::run_shell(std::string(VILD_BUILD_DIR) + "/../tools/collect_results.sh " + d + " " + kept)
                .exit_code,
            0);
  EXPECT_TRUE(fs::exists(kept + "/pendulum/trpo/seed1/summary.json"));
  EXPECT_FALSE(fs::exists(kept + "/pendulum/trpo/seed1/checkpoints"));
  EXPECT_FALSE(fs::exists(kept + "/pendulum/trpo/seed1/metrics.csv"));
  ASSERT_EQ(run_vild("experiment report " + kept + " --no-plots").exit_code, 0);
  EXPECT_EQ(read_file(kept + "/report/results.csv"), read_file(d + "/report/results.csv"));
  fs::remove_all(kept);
  fs::remove_all(d);
  fs::remove(d + ".runner1.log");
}

TEST(ExperimentRun, FailedRunIsReportedAndOthersFinish) {
  const std::string d = fresh_dir("fail");
  write_file(d + ".json", R"J({
    "name": "failing", "seeds": [1], "steps": 600,
    "common_args": {"train": ["--quiet", "--torch-threads", "1", "--threads", "1", "--eval-every", "200",
                              "--eval-episodes", "1", "--algo", "trpo", "--trpo.batch-size", "200"]},
    "tasks": [{"id": "p", "env": "Pendulum-v0"}],
    "methods": [{"id": "ok"}, {"id": "bad", "args": ["--no-such-option"]}]})J");
  const auto r = run_vild("experiment run " + d + ".json --out " + d + " --jobs 2 --plain");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAILED p/bad/seed1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no-such-option"), std::string::npos) << r.output;  // the log's tail
  EXPECT_EQ(experiment::run_state(d + "/runs/p/ok/seed1"), experiment::RunState::kFinished);
  // missing data is caught before anything starts
  write_file(d + "b.json", R"J({"name": "nodata", "seeds": [1], "steps": 10,
    "tasks": [{"id": "p", "env": "Pendulum-v0", "demos": ["/nonexistent/x.h5"]}],
    "methods": [{"id": "m", "args": ["--demos", "${demos}"]}]})J");
  const auto r2 = run_vild("experiment run " + d + "b.json --out " + d + "b --plain");
  EXPECT_EQ(r2.exit_code, 1) << r2.output;
  EXPECT_NE(r2.output.find("/nonexistent/x.h5' not found"), std::string::npos) << r2.output;
  EXPECT_FALSE(fs::exists(d + "b"));
  fs::remove_all(d);
  fs::remove(d + ".json");
  fs::remove(d + "b.json");
}

// a copy of the program outside build/ still finds the shipped specs by name (VILD_SPEC_DIR)
TEST(Experiment, SpecNamesResolveFromACopiedBinary) {
  const std::string dir = fresh_dir("copied_bin");
  fs::create_directories(dir);
  const std::string copy = dir + "/vild";
  fs::copy_file(std::string(VILD_BUILD_DIR) + "/vild", copy);
  const auto r = test::run_shell("cd " + dir + " && ./vild experiment run tiny --out " + dir +
                                 "/exp --dry-run 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pendulum/sac/seed1"), std::string::npos) << r.output;
  const auto bad = test::run_shell("cd " + dir + " && ./vild experiment run nosuch --out " + dir +
                                   "/exp --dry-run 2>&1");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("tried"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(Experiment, ThreadsPerRunReplacesTheSpecsThreads) {
  using V = std::vector<std::string>;
  EXPECT_EQ(experiment::with_run_threads(V{"train", "--threads", "1", "--quiet"}, 2),
            (V{"train", "--threads", "2", "--quiet"}));
  EXPECT_EQ(experiment::with_run_threads(V{"bc", "--quiet"}, 2), (V{"bc", "--quiet", "--threads", "2"}));
}

TEST(ExperimentRunner, OnlySelectsByAnyCommaSeparatedSubstring) {
  EXPECT_TRUE(experiment::run_selected("normal/gail/seed1", ""));
  EXPECT_TRUE(experiment::run_selected("normal/gail/seed1", "gail"));
  EXPECT_FALSE(experiment::run_selected("normal/gail/seed1", "vild_is"));
  EXPECT_TRUE(experiment::run_selected("normal/gail/seed1", "normal/vild_is/,normal/gail/seed1"));
  EXPECT_TRUE(experiment::run_selected("normal/vild_is/seed3", "normal/vild_is/,normal/gail/seed1"));
  EXPECT_FALSE(experiment::run_selected("normal/gail/seed2", "normal/vild_is/,normal/gail/seed1"));
  EXPECT_FALSE(experiment::run_selected("normal/gail/seed2", ",,"));  // empty parts match nothing
}

TEST(LearningSpeed, HalfWayStepsAndTheRankTestByHand) {
  using experiment::Curve;
  const std::vector<double> steps = {0, 1, 2, 3, 4, 5};
  // theirs: start (0 + 0) / 2 over their first 2 evaluations = 0; final 100 -> half-way 50
  const std::vector<Curve> theirs = {{steps, {0, 0, 60, 60, 100, 100}}, {steps, {0, 0, 0, 80, 100, 100}},
                                     {steps, {0, 0, 100, 100, 100, 100}}};
  // ours: window means reach 50 at step 5, and never
  const std::vector<Curve> ours = {{steps, {0, 0, 0, 0, 40, 60}}, {steps, {0, 0, 0, 0, 0, 90}}};
  const auto s = experiment::learning_speed(ours, theirs, 100.0, 2);
  EXPECT_DOUBLE_EQ(s.start, 0.0);
  EXPECT_DOUBLE_EQ(s.level, 50.0);
  ASSERT_EQ(s.theirs.size(), 3u);
  // window means: (0,60) 30, (60,60) 60 at 3; (0,80) 40, (80,100) 90 at 4; (0,100) 50 at 2
  EXPECT_DOUBLE_EQ(s.theirs[0], 3.0);
  EXPECT_DOUBLE_EQ(s.theirs[1], 4.0);
  EXPECT_DOUBLE_EQ(s.theirs[2], 2.0);
  ASSERT_EQ(s.ours.size(), 2u);
  EXPECT_DOUBLE_EQ(s.ours[0], 5.0);
  EXPECT_TRUE(std::isinf(s.ours[1]));
  EXPECT_DOUBLE_EQ(s.theirs_median, 3.0);
  EXPECT_TRUE(std::isinf(s.ours_median));
  // ours above all of theirs: U = 6 of 6 pairs; 2 of the C(5,2) = 10 splits are as extreme
  EXPECT_TRUE(s.exact);
  EXPECT_NEAR(s.p, 0.2, 1e-12);
  EXPECT_EQ(experiment::steps_text(1.38e6), "1.38M");
  EXPECT_EQ(experiment::steps_text(850000), "850k");
  EXPECT_EQ(experiment::steps_text(s.ours[1]), "never");
  // no half-way point when their final is not above their start
  EXPECT_TRUE(std::isnan(experiment::learning_speed(ours, theirs, -1.0, 2).level));
  EXPECT_TRUE(std::isnan(experiment::learning_speed(ours, {}, 100.0, 2).p));
}

}  // namespace
}  // namespace vild
