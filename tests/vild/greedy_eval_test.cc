// tests of vild/greedy_eval.h: how greedy test episodes end (their lengths, the time limit's ends)
#include "vild/greedy_eval.h"

#include <ATen/Functions.h>
#include <gtest/gtest.h>

#include "envs/env_pool.h"

namespace vild {
namespace {

// Pendulum never ends by itself: every episode is cut by its 200-step time limit
TEST(GreedyEval, PendulumEpisodesEndAtTheTimeLimit) {
  const auto zero_torque = [](const at::Tensor& obs) { return at::zeros({obs.size(0), 1}); };
  const EvalResult r = evaluate_greedy("Pendulum-v0", zero_torque, 3, 7, 1);
  ASSERT_EQ(r.returns.size(), 3u);
  ASSERT_EQ(r.lengths.size(), 3u);
  ASSERT_EQ(r.truncated.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.lengths[i], 200) << i;
    EXPECT_EQ(r.truncated[i], 1) << i;
  }
}

// a lander with its engines off falls: each episode ends by the env (a crash or a rest on the
// ground) long before the 1000-step limit, and the lengths are those of one episode per env
TEST(GreedyEval, AFallingLanderEndsByTheEnvAndRecordsEachLength) {
  const auto off = [](const at::Tensor& obs) { return at::zeros({obs.size(0), 2}); };
  const EvalResult r = evaluate_greedy("LunarLanderContinuous-v2", off, 4, 3, 1);
  ASSERT_EQ(r.lengths.size(), 4u);
  envs::EnvPoolOptions po;
  po.num_envs = 1;
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.truncated[i], 0) << i;
    EXPECT_GT(r.lengths[i], 10) << i;
    EXPECT_LT(r.lengths[i], 1000) << i;
    // the same episode alone on a pool of one env seeded 3 + i
    po.seed = 3 + i;
    envs::EnvPool pool("LunarLanderContinuous-v2", po);
    ActionScaler scaler(pool.spec());
    EpisodeEnds ends;
    const auto ret = run_greedy_episodes(pool, off, scaler, true, &ends);
    ASSERT_EQ(ends.lengths.size(), 1u);
    EXPECT_EQ(ends.lengths[0], r.lengths[i]) << i;
    EXPECT_DOUBLE_EQ(ret[0], r.returns[i]) << i;
  }
}

}  // namespace
}  // namespace vild
