// `vild bc` end to end on the authors' Pendulum-v0 data: every method writes a complete run
// directory, --resume continues exactly, usage errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_skip.h"
#include "tests/tools/test_util.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const fs::path kPendulum = fs::path(VILD_SHARED_DIR) / "datasets/vild/TRAJ_h5/Pendulum-v0";

std::string fresh_dir(const std::string& name) { return test::fresh_dir("bc", name); }

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  return test::csv_fields(path);
}

using test::deterministic_rows;

std::string demos_arg() {
  return "--demos '" + (kPendulum / "Pendulum-v0_TRAJ-N1000_normal*.h5").string() + "'";
}

#define SKIP_WITHOUT_DATA()                                            \
  if (!fs::exists(kPendulum / "Pendulum-v0_TRAJ-N1000_normal0.01.h5")) \
  VILD_SKIP_OR_FAIL(kPendulum << " not found (shared datasets absent)")

TEST(BcCli, EveryMethodWritesACompleteRunDirectory) {
  SKIP_WITHOUT_DATA();
  for (const std::string method : {"bc", "coteaching", "bcd"}) {
    const std::string out = fresh_dir(method);
    // --bcd.* applies to --method bcd only (an option of another method is a usage error)
    const std::string bcd_args = method == "bcd" ? " --bcd.bc-steps 50" : "";
    const auto r = run_vild("bc --method " + method + " --env Pendulum-v0 " + demos_arg() +
                            " --steps 300 --eval-every 100 --eval-episodes 2" + bcd_args +
                            " --seed 3 --quiet --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const RunDir rd{out};
    ASSERT_TRUE(file_exists(rd.config()));
    ASSERT_TRUE(file_exists(rd.latest_checkpoint()));
    const auto rows = read_csv(rd.progress_csv());
    ASSERT_EQ(rows.size(), 5u) << method;  // header + steps 0, 100, 200, 300
    const std::vector<std::string> head = {"step",           "wall_s",          "eval_return_mean",
                                           "eval_return_se", "eval_return_min", "eval_return_max",
                                           "mse_train"};
    for (size_t i = 0; i < head.size(); ++i) EXPECT_EQ(rows[0][i], head[i]) << method;
    if (method == "bcd") {
      ASSERT_EQ(rows[0].size(), 8u + 10u);
      EXPECT_EQ(rows[0][8], "cov_k0");
      EXPECT_EQ(rows[0][17], "cov_k9");
    }
    EXPECT_EQ(rows[4][0], "300");
    for (size_t i = 1; i < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), rows[0].size());
      for (const auto& f : rows[i]) EXPECT_FALSE(f.empty()) << method << " row " << i;
      const double ret = std::stod(rows[i][2]);
      EXPECT_TRUE(ret < 0 && ret > -2000) << ret;  // Pendulum returns lie in (-1700, 0]
    }
    // the regression makes progress: the MSE at step 300 is below the one at step 0
    EXPECT_LT(std::stod(rows[4][6]), std::stod(rows[1][6])) << method;
    const Json s = read_json_file(rd.summary_json());
    for (const char* k : {"final_score", "steps", "wall_s", "method", "env_id", "seed", "config",
                          "update_ms_per_step"})
      EXPECT_TRUE(s.contains(k)) << method << " " << k;
    EXPECT_EQ(s.at("method").get<std::string>(), method);
    EXPECT_EQ(s.at("steps").get<int64_t>(), 300);
    if (method == "bcd") {
      for (const char* k : {"cov_estimate", "cov_true", "cov_spearman"})
        EXPECT_TRUE(s.contains(k)) << k;
      EXPECT_EQ(s.at("cov_estimate").size(), 10u);
    }
  }
}

TEST(BcCli, ResumeContinuesExactly) {
  SKIP_WITHOUT_DATA();
  const std::string common = "bc --method bcd --env Pendulum-v0 " + demos_arg() +
                             " --eval-every 50 --eval-episodes 2 --bcd.bc-steps 20 --seed 5 "
                             "--checkpoint-every 50 --checkpoint-interval-s 0 --quiet";
  const std::string ref = fresh_dir("ref"), part = fresh_dir("part");
  ASSERT_EQ(run_vild(common + " --steps 200 --out " + ref).exit_code, 0);
  const auto r1 = run_vild(common + " --steps 100 --out " + part);
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const auto r2 = run_vild("bc --resume " + part + " --steps 200");
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  EXPECT_EQ(deterministic_rows(RunDir{part}.progress_csv()),
            deterministic_rows(RunDir{ref}.progress_csv()));
  EXPECT_EQ(read_json_file(RunDir{part}.summary_json()).at("final_score").get<double>(),
            read_json_file(RunDir{ref}.summary_json()).at("final_score").get<double>());
}

// evaluation on a second thread (a frozen copy of the policy) logs the rows of in-place
// evaluation, for every method, and an async run stopped and resumed equals the whole one
TEST(BcCli, AsyncEvaluationLogsTheSameRowsAndResumes) {
  SKIP_WITHOUT_DATA();
  for (const std::string m : {"bc", "coteaching", "bcd"}) {
    SCOPED_TRACE(m);
    const std::string common = "bc --method " + m + " --env Pendulum-v0 " + demos_arg() +
                               " --eval-every 40 --eval-episodes 3" +
                               (m == "bcd" ? " --bcd.bc-steps 20" : "") +
                               " --seed 4 --checkpoint-every 40 --checkpoint-interval-s 0 --quiet";
    const std::string sync = fresh_dir("sync_" + m), async = fresh_dir("async_" + m),
                      part = fresh_dir("apart_" + m);
    ASSERT_EQ(run_vild(common + " --steps 200 --async-eval off --out " + sync).exit_code, 0);
    const auto ra = run_vild(common + " --steps 200 --threads 2 --out " + async);  // auto: on
    ASSERT_EQ(ra.exit_code, 0) << ra.output;
    const auto rows = deterministic_rows(RunDir{sync}.progress_csv());
    EXPECT_EQ(rows.size(), 7u);  // the header and steps 0, 40, ..., 200
    EXPECT_EQ(deterministic_rows(RunDir{async}.progress_csv()), rows);
    ASSERT_EQ(run_vild(common + " --steps 100 --async-eval on --out " + part).exit_code, 0);
    const auto rr = run_vild("bc --resume " + part + " --steps 200");
    ASSERT_EQ(rr.exit_code, 0) << rr.output;
    EXPECT_EQ(deterministic_rows(RunDir{part}.progress_csv()), rows);
    EXPECT_EQ(read_json_file(RunDir{part}.summary_json()).at("final_score").get<double>(),
              read_json_file(RunDir{sync}.summary_json()).at("final_score").get<double>());
  }
}

// `vild eval` and `vild export` read `vild bc` runs: the exported module acts with the run's test
// action, and vild_deploy's episodes are those of `vild eval`
TEST(BcCli, EvalAndExportOfEveryMethodAgreeWithDeploy) {
  SKIP_WITHOUT_DATA();
  for (const std::string m :
       {"bc --test-action double-tanh", "coteaching", "bcd --bcd.bc-steps 20"}) {
    SCOPED_TRACE(m);
    const std::string out = fresh_dir("ex" + std::to_string(m.size()));
    const auto r = run_vild("bc --method " + m + " --env Pendulum-v0 " + demos_arg() +
                            " --steps 300 --eval-every 100 --eval-episodes 2 --quiet --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto ev = run_vild("eval --checkpoint " + out + " --episodes 3 --seed 5 --json");
    ASSERT_EQ(ev.exit_code, 0) << ev.output;
    const Json je = Json::parse(ev.output);
    EXPECT_EQ(je.at("training_steps").get<int64_t>(), 300);
    EXPECT_EQ(je.at("algo").get<std::string>(), "supervised");
    const std::string pt = out + "/policy.pt";
    const auto ex = run_vild("export --checkpoint " + out + " --out " + pt + " --json");
    ASSERT_EQ(ex.exit_code, 0) << ex.output;
    EXPECT_EQ(Json::parse(ex.output).at("method").get<std::string>(), m.substr(0, m.find(' ')));
    const auto dp = test::run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + pt +
                                    " --episodes 3 --seed 5 --json 2>&1");
    ASSERT_EQ(dp.exit_code, 0) << dp.output;
    const double me = je.at("mean_return").get<double>();
    EXPECT_NEAR(Json::parse(dp.output).at("mean_return").get<double>(), me,
                1e-6 * std::max(1.0, std::abs(me)))
        << ev.output << "\n"
        << dp.output;
    // demonstrations are collected from RL experts only: a clear refusal
    const auto col = run_vild("collect --env Pendulum-v0 --expert " + out + " --out " + out + "/d");
    EXPECT_NE(col.exit_code, 0);
    EXPECT_NE(col.output.find("vild bc"), std::string::npos) << col.output;
  }
}

TEST(BcCli, DoubleTanhTestActionIsAnOption) {
  SKIP_WITHOUT_DATA();
  const std::string out = fresh_dir("dt");
  const auto r = run_vild("bc --method bc --env Pendulum-v0 " + demos_arg() +
                          " --steps 10 --eval-every 10 --eval-episodes 2 --test-action double-tanh "
                          "--quiet --out " +
                          out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(
      read_json_file(RunDir{out}.summary_json()).at("bc").at("test_action").get<std::string>(),
      "double-tanh");
}

TEST(BcCli, UsageErrors) {
  const auto m = run_vild("bc --method dagger --env Pendulum-v0 --demos x.h5 --out /tmp/x");
  EXPECT_NE(m.exit_code, 0);
  EXPECT_NE(m.output.find("dagger"), std::string::npos) << m.output;
  EXPECT_EQ(run_vild("bc --method bc --env Nope-v0 --demos x.h5 --out /tmp/x").exit_code, 2);
  const auto r = run_vild("bc --method bc --env Pendulum-v0 --demos /nonexistent/x.h5 --out " +
                          fresh_dir("missing"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("x.h5"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace vild
