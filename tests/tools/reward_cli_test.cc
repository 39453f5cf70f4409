// `vild reward`: a run's learned reward on its own demonstrations and on files given with --demos
// (seeded Pendulum-v0 runs on the shared data), and the errors for runs without a learned reward
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/test_skip.h"
#include "tests/tools/test_util.h"
#include "vild/json_io.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const std::string kData = std::string(VILD_SHARED_DIR) + "/datasets/vild/TRAJ_h5/Pendulum-v0";

std::string fresh_dir(const std::string& name) { return test::fresh_dir("reward", name); }

std::string train(const std::string& method, int steps = 2000) {
  const std::string out = fresh_dir(method + std::to_string(steps));
  const std::string demos = method == "rl" ? ""
                                           : " --method " + method + " --demos '" + kData +
                                                 "/Pendulum-v0_TRAJ-N1000_normal*.h5'";
  const auto r =
      run_vild("train --env Pendulum-v0 --algo trpo" + demos + " --steps " + std::to_string(steps) +
               " --seed 5 --eval-every 1000 --eval-episodes 1 --quiet "
               "--out " +
               out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

class RewardCli : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!fs::exists(kData)) VILD_SKIP_OR_FAIL("no shared Pendulum-v0 data at " << kData);
  }
};

TEST_P(RewardCli, ScoresEveryDemonstratorOfTheRun) {
  const std::string method = GetParam();
  const std::string out = train(method);
  const auto r = run_vild("reward --checkpoint " + out + " --json --episodes 3 --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = parse_json(r.output, "vild reward --json");
  EXPECT_EQ(j.at("method").get<std::string>(), method);
  EXPECT_EQ(j.at("training_steps").get<int64_t>(), 2000);
  EXPECT_TRUE(j.at("own_demonstrations").get<bool>());
  const Json& d = j.at("demonstrators");
  ASSERT_EQ(d.size(), 10u);  // the ten N1000 levels, 0.01 ... 1.0
  double previous_level = -1;
  for (const Json& e : d) {
    EXPECT_EQ(e.at("rows").get<int64_t>(), 1000) << e.dump();
    EXPECT_TRUE(std::isfinite(e.at("reward_mean").get<double>())) << e.dump();
    EXPECT_GT(e.at("reward_sd").get<double>(), 0.0) << e.dump();
    EXPECT_TRUE(std::isfinite(e.at("mean_return").get<double>())) << e.dump();
    EXPECT_GT(e.at("noise_level").get<double>(), previous_level);  // in level order
    previous_level = e.at("noise_level").get<double>();
  }
  // the policy's own greedy episodes: the same episodes as `vild eval` (same seed), 200 rows each
  const Json& agent = j.at("agent");
  EXPECT_EQ(agent.at("episodes").get<int64_t>(), 3);
  EXPECT_EQ(agent.at("rows").get<int64_t>(), 600);
  EXPECT_TRUE(std::isfinite(agent.at("reward_mean").get<double>())) << agent.dump();
  const auto ev = run_vild("eval --checkpoint " + out + " --episodes 3 --seed 4 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  EXPECT_NEAR(agent.at("mean_return").get<double>(),
              parse_json(ev.output, "vild eval --json").at("mean_return").get<double>(), 1e-3);
  const double rho = j.at("spearman_return").get<double>();
  EXPECT_GE(rho, -1.0);
  EXPECT_LE(rho, 1.0);
  // one file given with --demos is scored by the same reward: the same mean as in the full set
  const std::string one = kData + "/Pendulum-v0_TRAJ-N1000_normal0.40.h5";
  const auto r1 = run_vild("reward --checkpoint " + out + " --json --episodes 0 --demos " + one);
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const Json j1 = parse_json(r1.output, "vild reward --json --demos");
  EXPECT_FALSE(j1.at("own_demonstrations").get<bool>());
  ASSERT_EQ(j1.at("demonstrators").size(), 1u);
  EXPECT_NEAR(j1.at("demonstrators")[0].at("reward_mean").get<double>(),
              d[4].at("reward_mean").get<double>(), 1e-9);
  EXPECT_TRUE(j1.at("spearman_return").is_null());
  EXPECT_FALSE(j1.contains("agent"));
  // the table names every file and the rank correlations
  const auto text = run_vild("reward --checkpoint " + out + " --episodes 1");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("normal0.90.h5"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("Spearman(reward mean, return)"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("the policy (greedy episodes: 1)"), std::string::npos) << text.output;
  // the reward is the checkpoint's: the same seed stopped after half the steps scores otherwise
  const std::string half = train(method, 1000);
  const auto rh = run_vild("reward --checkpoint " + half + " --json --episodes 0");
  ASSERT_EQ(rh.exit_code, 0) << rh.output;
  const Json jh = parse_json(rh.output, "vild reward --json (1000 steps)");
  EXPECT_EQ(jh.at("training_steps").get<int64_t>(), 1000);
  EXPECT_NE(jh.at("demonstrators")[0].at("reward_mean").get<double>(),
            d[0].at("reward_mean").get<double>());
  fs::remove_all(out);
  fs::remove_all(half);
}

INSTANTIATE_TEST_SUITE_P(Methods, RewardCli, ::testing::Values("vild", "gail", "uid", "rilco"));

TEST(RewardCliErrors, ARunWithoutALearnedRewardIsRefused) {
  const std::string out = train("rl");
  const auto r = run_vild("reward --checkpoint " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("has no learned reward"), std::string::npos) << r.output;
  const auto none = run_vild("reward --checkpoint " + out + "/nowhere");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("is not a checkpoint file or a run directory"), std::string::npos)
      << none.output;
  fs::remove_all(out);
}

}  // namespace
}  // namespace vild
