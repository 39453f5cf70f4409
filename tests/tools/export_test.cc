// `vild export` and build/vild_deploy end to end: a tiny SAC run exported to TorchScript, checked
// against Python's torch.jit.load (skipped without Python torch) and against `vild eval`
#include <torch/script.h>

#include <ATen/Functions.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "tests/tools/test_util.h"
#include "vild/json_io.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

using test::run_shell;

// one tiny trained SAC run and its export, shared by the tests of this file
class ExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("vild_export_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    run_dir_ = dir_ + "/run";
    policy_ = dir_ + "/policy.pt";
    const auto t = run_vild("train --env Pendulum-v0 --algo sac --steps 600 --sac.random-steps 200 "
                            "--sac.update-after 100 --eval-every 300 --eval-episodes 2 --seed 3 "
                            "--quiet --out " + run_dir_);
    train_ok_ = t.exit_code == 0;
    train_output_ = t.output;
    if (!train_ok_) return;
    const auto e = run_vild("export --checkpoint " + run_dir_ + " --out " + policy_ + " --json");
    export_ok_ = e.exit_code == 0;
    export_output_ = e.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  void SetUp() override {
    ASSERT_TRUE(train_ok_) << train_output_;
    ASSERT_TRUE(export_ok_) << export_output_;
  }

  static std::string dir_, run_dir_, policy_, train_output_, export_output_;
  static bool train_ok_, export_ok_;
};
std::string ExportTest::dir_, ExportTest::run_dir_, ExportTest::policy_, ExportTest::train_output_,
    ExportTest::export_output_;
bool ExportTest::train_ok_ = false, ExportTest::export_ok_ = false;

TEST_F(ExportTest, JsonAndAttributes) {
  const Json j = Json::parse(export_output_);
  EXPECT_EQ(j.at("algo").get<std::string>(), "sac");
  EXPECT_EQ(j.at("env").get<std::string>(), "Pendulum-v0");
  torch::jit::Module m = torch::jit::load(policy_);
  EXPECT_EQ(m.attr("env_id").toStringRef(), "Pendulum-v0");
  EXPECT_EQ(m.attr("algorithm").toStringRef(), "sac");
  EXPECT_EQ(m.attr("method").toStringRef(), "rl");
  EXPECT_EQ(m.attr("obs_dim").toInt(), 3);
  EXPECT_EQ(m.attr("act_dim").toInt(), 1);
  EXPECT_EQ(m.attr("training_steps").toInt(), j.at("training_steps").get<int64_t>());
  at::Tensor a = m.forward({at::randn({4, 3})}).toTensor();
  EXPECT_LE(a.abs().max().item<float>(), 2.f);
}

TEST_F(ExportTest, PythonTorchJitLoadMatchesCpp) {
  // the first Python with torch: python3 on PATH, else the system one (Debian's python3-torch)
  std::string python;
  for (const char* p : {"python3", "/usr/bin/python3"}) {
    if (run_shell(std::string(p) + " -c 'import torch' >/dev/null 2>&1").exit_code == 0) {
      python = p;
      break;
    }
  }
  if (python.empty()) GTEST_SKIP() << "no python3 with torch (python3 -c 'import torch' fails)";
  // fixed observations (the rows written into the Python snippet)
  const std::vector<std::array<float, 3>> rows = {
      {1.f, 0.f, 0.f}, {0.f, 1.f, -3.5f}, {-0.7071f, 0.7071f, 8.f}, {0.25f, -0.9682f, 0.125f}};
  at::Tensor obs = at::empty({static_cast<int64_t>(rows.size()), 3});
  std::ostringstream py_rows;
  py_rows.precision(9);
  for (size_t i = 0; i < rows.size(); ++i) {
    py_rows << (i ? "," : "") << "[";
    for (int j = 0; j < 3; ++j) {
      obs[static_cast<int64_t>(i)][j] = rows[i][static_cast<size_t>(j)];
      py_rows << (j ? "," : "") << rows[i][static_cast<size_t>(j)];
    }
    py_rows << "]";
  }
  torch::jit::Module m = torch::jit::load(policy_);
  at::Tensor cpp = m.forward({obs}).toTensor().contiguous();
  const std::string script =
      "import torch; m = torch.jit.load('" + policy_ + "'); "
      "o = torch.tensor([" + py_rows.str() + "], dtype=torch.float32); "
      "a = m(o).reshape(-1).tolist(); s = m(o[1]).reshape(-1).tolist(); "
      "print(' '.join(repr(x) for x in a + s)); print(m.env_id, m.obs_dim, m.algorithm)";
  const auto r = run_shell(python + " -c \"" + script + "\" 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream in(r.output);
  for (int64_t i = 0; i < cpp.size(0); ++i) {
    double v = 0;
    ASSERT_TRUE(in >> v) << r.output;
    EXPECT_NEAR(v, cpp[i][0].item<float>(), 1e-6) << "row " << i;
  }
  double single = 0;
  ASSERT_TRUE(in >> single) << r.output;
  EXPECT_NEAR(single, cpp[1][0].item<float>(), 1e-6);
  std::string env, algo;
  int obs_dim = 0;
  ASSERT_TRUE(in >> env >> obs_dim >> algo) << r.output;
  EXPECT_EQ(env, "Pendulum-v0");
  EXPECT_EQ(obs_dim, 3);
  EXPECT_EQ(algo, "sac");
}

TEST_F(ExportTest, DeployReturnsMatchEval) {
  const auto ev = run_vild("eval --checkpoint " + run_dir_ + " --episodes 3 --seed 5 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const auto dp = run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + policy_ +
                            " --episodes 3 --seed 5 --json 2>&1");
  ASSERT_EQ(dp.exit_code, 0) << dp.output;
  const Json je = Json::parse(ev.output), jd = Json::parse(dp.output);
  const double me = je.at("mean_return").get<double>(), md = jd.at("mean_return").get<double>();
  // the greedy action computes exactly what the exported module computes (nets::ExactTorchOpsGuard),
  // so the returns agree to the printed precision
  EXPECT_NEAR(md, me, 1e-6 * std::max(1.0, std::abs(me))) << ev.output << "\n" << dp.output;
  const auto& re = je.at("returns");
  const auto& rd = jd.at("returns");
  ASSERT_EQ(re.size(), 3u);
  ASSERT_EQ(rd.size(), 3u);
  for (size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(rd[i].get<double>(), re[i].get<double>(), 1e-6 * std::max(1.0, std::abs(re[i].get<double>())));
}

// TRPO and PPO runs (Gaussian policies) export and replay exactly too
TEST(ExportOnPolicy, TrpoAndPpoRunsExportAndMatchEval) {
  const std::string dir =
      (fs::temp_directory_path() / ("vild_export_onpolicy_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  for (const std::string algo : {"trpo", "ppo"}) {
    const std::string run = dir + "/" + algo, policy = dir + "/" + algo + ".pt";
    const auto t = run_vild("train --env Pendulum-v0 --algo " + algo +
                            " --steps 2000 --eval-every 1000 --eval-episodes 2 --seed 2 --quiet --out " + run);
    ASSERT_EQ(t.exit_code, 0) << t.output;
    const auto e = run_vild("export --checkpoint " + run + " --out " + policy + " --json");
    ASSERT_EQ(e.exit_code, 0) << e.output;
    EXPECT_EQ(Json::parse(e.output).at("algo").get<std::string>(), algo);
    const auto ev = run_vild("eval --checkpoint " + run + " --episodes 2 --seed 7 --json");
    ASSERT_EQ(ev.exit_code, 0) << ev.output;
    const auto dp = run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + policy +
                              " --episodes 2 --seed 7 --json 2>&1");
    ASSERT_EQ(dp.exit_code, 0) << dp.output;
    const double me = Json::parse(ev.output).at("mean_return").get<double>();
    const double md = Json::parse(dp.output).at("mean_return").get<double>();
    EXPECT_NEAR(md, me, 1e-6 * std::max(1.0, std::abs(me))) << algo;
  }
  fs::remove_all(dir);
}

TEST_F(ExportTest, Errors) {
  const auto missing = run_vild("export --checkpoint " + dir_ + "/nope --out " + dir_ + "/x.pt");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  const auto bad_out =
      run_vild("export --checkpoint " + run_dir_ + " --out " + dir_ + "/no/such/dir/p.pt");
  EXPECT_NE(bad_out.exit_code, 0) << bad_out.output;
  const auto no_policy = run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy 2>&1");
  EXPECT_EQ(no_policy.exit_code, 2) << no_policy.output;
  torch::jit::Module m = torch::jit::load(policy_);
  EXPECT_ANY_THROW(m.forward({at::randn({2, 4})}));
}

}  // namespace
}  // namespace vild
