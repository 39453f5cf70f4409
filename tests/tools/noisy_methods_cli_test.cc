// `vild train --method rilco|uid` (TRPO, PPO, SAC) and `vild bc --method bcnd` end to end on the
// authors' Pendulum-v0 demonstrations: complete run directories with each method's summary block
// and losses, exact --resume, and `vild eval` / `vild export` / vild_deploy agreeing.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/tools/test_util.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const std::string kData = std::string(VILD_SHARED_DIR) + "/datasets/vild/TRAJ_h5/Pendulum-v0";
const std::string kDemos = "--demos '" + kData + "/Pendulum-v0_TRAJ-N1000_normal*.h5'";

std::string fresh_dir(const std::string& name) { return test::fresh_dir("nm", name); }

std::vector<std::vector<std::string>> read_csv(const std::string& path) { return test::csv_fields(path); }

// the column `name` of every data row
std::vector<std::string> column(const std::string& path, const std::string& name) {
  const auto rows = read_csv(path);
  std::vector<std::string> out;
  if (rows.empty()) return out;
  const auto it = std::find(rows[0].begin(), rows[0].end(), name);
  if (it == rows[0].end()) return out;
  const auto c = static_cast<size_t>(it - rows[0].begin());
  for (size_t i = 1; i < rows.size(); ++i) out.push_back(c < rows[i].size() ? rows[i][c] : "");
  return out;
}

std::string metrics_header(const std::string& run) {
  std::ifstream in(run + "/metrics.csv");
  std::string h;
  std::getline(in, h);
  return h;
}

class NoisyMethodsCli : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!fs::exists(kData)) GTEST_SKIP() << "no shared Pendulum-v0 data at " << kData;
  }
};

std::string train_cmd(const std::string& method, const std::string& algo, int64_t steps) {
  std::string c = "train --env Pendulum-v0 --algo " + algo + " --method " + method + " " + kDemos +
                  " --steps " + std::to_string(steps) + " --seed 3 --eval-every 1000 --eval-episodes 2 --quiet";
  if (algo == "sac") c += " --sac.random-steps 500 --sac.update-after 500";
  return c;
}

TEST_P(NoisyMethodsCli, RunsUnderTrpoPpoAndSac) {
  const std::string m = GetParam();
  for (const std::string algo : {"trpo", "ppo", "sac"}) {
    SCOPED_TRACE(algo);
    const std::string out = fresh_dir(m + "_" + algo);
    const auto r = run_vild(train_cmd(m, algo, 2000) + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto ret = column(RunDir{out}.progress_csv(), "eval_return_mean");
    ASSERT_EQ(ret.size(), 3u);  // steps 0, 1000, 2000
    for (const auto& v : ret) {
      const double x = std::strtod(v.c_str(), nullptr);
      EXPECT_TRUE(std::isfinite(x) && x <= 0 && x >= -2000) << v;
    }
    const Json s = read_json_file(RunDir{out}.summary_json());
    EXPECT_EQ(s.at("method").get<std::string>(), m);
    ASSERT_TRUE(s.contains(m)) << "summary.json lacks the method's block";
    EXPECT_TRUE(std::isfinite(s.at("final_score").get<double>()));
    EXPECT_NE(metrics_header(out).find(m + "/loss"), std::string::npos) << metrics_header(out);
    if (m == "rilco") {
      EXPECT_EQ(s.at("rilco").at("mix").get<double>(), 0.5);
      EXPECT_NE(metrics_header(out).find("rilco/pseudo1"), std::string::npos);
    }
    if (m == "uid") {
      EXPECT_EQ(s.at("uid").at("alpha").get<double>(), 0.7);
      // the authors' runs: no non-negative correction unless --uid.non-negative true
      EXPECT_FALSE(s.at("uid").at("non_negative").get<bool>());
    }
  }
}

TEST_P(NoisyMethodsCli, ResumeContinuesExactlyAndExports) {
  const std::string m = GetParam();
  const std::string extra = " --checkpoint-every 1000 --checkpoint-interval-s 0";
  const std::string ref = fresh_dir(m + "_ref"), half = fresh_dir(m + "_half");
  ASSERT_EQ(run_vild(train_cmd(m, "trpo", 3000) + extra + " --out " + ref).exit_code, 0);
  ASSERT_EQ(run_vild(train_cmd(m, "trpo", 1500) + extra + " --out " + half).exit_code, 0);
  const auto r = run_vild("train --resume " + half + " --steps 3000 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = column(RunDir{ref}.progress_csv(), "eval_return_mean");
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(column(RunDir{half}.progress_csv(), "eval_return_mean"), a);
  // the trained policy exports and deploys with `vild eval`'s returns
  const std::string pt = ref + "/policy.pt";
  const auto ex = run_vild("export --checkpoint " + ref + " --out " + pt + " --json");
  ASSERT_EQ(ex.exit_code, 0) << ex.output;
  EXPECT_EQ(Json::parse(ex.output).at("method").get<std::string>(), m);
  const auto ev = run_vild("eval --checkpoint " + ref + " --episodes 2 --seed 5 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const auto dp = test::run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + pt +
                                  " --episodes 2 --seed 5 --json 2>&1");
  ASSERT_EQ(dp.exit_code, 0) << dp.output;
  const double me = Json::parse(ev.output).at("mean_return").get<double>();
  EXPECT_NEAR(Json::parse(dp.output).at("mean_return").get<double>(), me, 1e-6 * std::max(1.0, std::abs(me)));
}

INSTANTIATE_TEST_SUITE_P(NewMethods, NoisyMethodsCli, ::testing::Values("rilco", "uid"));

class BcndCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kData)) GTEST_SKIP() << "no shared Pendulum-v0 data at " << kData;
  }
};

const std::string kBcnd = "bc --method bcnd --env Pendulum-v0 " + kDemos +
                          " --eval-every 100 --eval-episodes 2 --bcnd.ensemble 3 --bcnd.round-steps 150 "
                          "--seed 5 --checkpoint-every 100 --checkpoint-interval-s 0 --quiet";

TEST_F(BcndCli, RunResumeEvalExport) {
  const std::string ref = fresh_dir("bcnd_ref"), part = fresh_dir("bcnd_part");
  const auto r = run_vild(kBcnd + " --steps 400 --out " + ref);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rounds = column(RunDir{ref}.progress_csv(), "bcnd_round");
  ASSERT_EQ(rounds.size(), 5u);  // steps 0, 100, ..., 400
  EXPECT_EQ(std::strtod(rounds.back().c_str(), nullptr), 2.0);  // step 399 is in round 2
  const Json s = read_json_file(RunDir{ref}.summary_json());
  EXPECT_EQ(s.at("method").get<std::string>(), "bcnd");
  EXPECT_EQ(s.at("bc").at("ensemble").get<int64_t>(), 3);
  EXPECT_NE(metrics_header(ref).find("bcnd/loss"), std::string::npos);
  // resume from a checkpoint inside round 1
  ASSERT_EQ(run_vild(kBcnd + " --steps 200 --out " + part).exit_code, 0);
  const auto rr = run_vild("bc --resume " + part + " --steps 400");
  ASSERT_EQ(rr.exit_code, 0) << rr.output;
  EXPECT_EQ(column(RunDir{part}.progress_csv(), "eval_return_mean"),
            column(RunDir{ref}.progress_csv(), "eval_return_mean"));
  EXPECT_EQ(column(RunDir{part}.progress_csv(), "mse_train"), column(RunDir{ref}.progress_csv(), "mse_train"));
  // eval and export use the whole ensemble: vild_deploy of the module equals `vild eval`
  const auto ev = run_vild("eval --checkpoint " + ref + " --episodes 3 --seed 5 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const std::string pt = ref + "/policy.pt";
  const auto ex = run_vild("export --checkpoint " + ref + " --out " + pt + " --json");
  ASSERT_EQ(ex.exit_code, 0) << ex.output;
  EXPECT_EQ(Json::parse(ex.output).at("method").get<std::string>(), "bcnd");
  const auto dp = test::run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + pt +
                                  " --episodes 3 --seed 5 --json 2>&1");
  ASSERT_EQ(dp.exit_code, 0) << dp.output;
  const double me = Json::parse(ev.output).at("mean_return").get<double>();
  EXPECT_NEAR(Json::parse(dp.output).at("mean_return").get<double>(), me, 1e-6 * std::max(1.0, std::abs(me)))
      << ev.output << "\n" << dp.output;
}

}  // namespace
}  // namespace vild
