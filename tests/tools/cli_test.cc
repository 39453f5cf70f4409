// the `vild` program: subcommands, --json contracts and error cases
#include <string>

#include <gtest/gtest.h>

#include "tests/tools/test_util.h"
#include "vild/blas_info.h"
#include "vild/json_io.h"

namespace vild {
namespace {

using test::run_vild;

TEST(Cli, EnvsListsPendulumAndHalfCheetah) {
  const auto r = run_vild("envs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Pendulum-v0"), std::string::npos);
  EXPECT_NE(r.output.find("HalfCheetah-v2"), std::string::npos);
}

// the kernels behind every wall time: OpenBLAS's own choice, or the one $OPENBLAS_CORETYPE names
TEST(Cli, VersionNamesTheBlasCore) {
  const std::string vild = std::string(VILD_BUILD_DIR) + "/vild --version 2>&1";
  const auto own = test::run_shell("env -u OPENBLAS_CORETYPE " + vild);
  ASSERT_EQ(own.exit_code, 0) << own.output;
  EXPECT_EQ(own.output.rfind("vild ", 0), 0u) << own.output;
  EXPECT_NE(own.output.find("\nBLAS: OpenBLAS 0."), std::string::npos) << own.output;
  EXPECT_NE(own.output.find(" (its own choice)"), std::string::npos) << own.output;
  const auto haswell = test::run_shell("OPENBLAS_CORETYPE=Haswell " + vild);
  ASSERT_EQ(haswell.exit_code, 0) << haswell.output;
  EXPECT_NE(haswell.output.find("core Haswell (OPENBLAS_CORETYPE=Haswell)"), std::string::npos)
      << haswell.output;
  EXPECT_EQ(openblas_core_name().empty(), false);  // this test binary links the same OpenBLAS
}

TEST(Cli, EnvsJsonHasSpecs) {
  const auto r = run_vild("envs --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = Json::parse(r.output);
  bool found = false;
  for (const auto& e : j) {
    if (e.at("id").get<std::string>() != "HalfCheetah-v2") continue;
    found = true;
    EXPECT_EQ(e.at("obs_dim").get<int64_t>(), 17);
    EXPECT_EQ(e.at("act_dim").get<int64_t>(), 6);
    EXPECT_EQ(e.at("max_episode_steps").get<int64_t>(), 1000);
    EXPECT_EQ(e.at("act_low")[0].get<double>(), -1.0);
  }
  EXPECT_TRUE(found);
}

TEST(Cli, RolloutJsonContract) {
  const auto r = run_vild("rollout --env Pendulum-v0 --policy random --episodes 20 --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = Json::parse(r.output);
  for (const char* k : {"mean_return", "std_return", "min_return", "max_return", "episodes",
                        "steps_per_second"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j.at("episodes").get<int64_t>(), 20);
  // gym's random Pendulum averages about -1200
  EXPECT_LT(j.at("mean_return").get<double>(), -800);
  EXPECT_GT(j.at("mean_return").get<double>(), -1600);
  EXPECT_LE(j.at("min_return").get<double>(), j.at("max_return").get<double>());
}

TEST(Cli, RolloutSameSeedSameReturnsAcrossThreadCounts) {
  const auto a = run_vild("rollout --env Pendulum-v0 --episodes 8 --num-envs 4 --threads 1 --seed 5 --json");
  const auto b = run_vild("rollout --env Pendulum-v0 --episodes 8 --num-envs 4 --threads 2 --seed 5 --json");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(Json::parse(a.output).at("mean_return").get<double>(),
            Json::parse(b.output).at("mean_return").get<double>());
}

TEST(Cli, ZeroPolicyIsDeterministic) {
  const auto r = run_vild("rollout --env HalfCheetah-v2 --policy zero --episodes 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // zero action: no control cost, the cheetah barely moves
  EXPECT_LT(std::abs(Json::parse(r.output).at("mean_return").get<double>()), 50.0);
}

TEST(Cli, UnknownEnvNamesOptionAndAcceptedValues) {
  const auto r = run_vild("rollout --env NoSuch-v0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--env"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("NoSuch-v0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Pendulum-v0"), std::string::npos) << r.output;
}

TEST(Cli, BadValuesExitNonZeroNamingTheOption) {
  auto r = run_vild("rollout --env Pendulum-v0 --policy magic");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--policy"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("random"), std::string::npos) << r.output;
  r = run_vild("rollout --env Pendulum-v0 --episodes 0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--episodes"), std::string::npos) << r.output;
  r = run_vild("rollout --env Pendulum-v0 --num-envs -3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--num-envs"), std::string::npos) << r.output;
  r = run_vild("rollout --env Pendulum-v0 --threads abc");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  r = run_vild("nosuchcommand");
  EXPECT_NE(r.exit_code, 0);
  r = run_vild("rollout");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--env"), std::string::npos) << r.output;
}

TEST(Cli, HeuristicOnEnvWithoutOneFailsClearly) {
  const auto r = run_vild("rollout --env HalfCheetah-v2 --policy heuristic");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("heuristic"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace vild
