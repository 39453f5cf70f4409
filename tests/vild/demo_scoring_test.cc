// vild/demo_scoring: every demonstrator's rows scored by a reward, against hand-computed means,
// spreads and rank correlations; the batches the reward sees (next states, episode ends, ids)
#include "vild/demo_scoring.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "vild/demonstrations.h"
#include "vild/reward_function.h"
#include "vild/transition.h"

namespace vild {
namespace {

// one file per demonstrator: obs_dim 2, act_dim 1; rows' first action column `act`, every row's
// env reward `env_reward`, episodes of `lengths`
DemoFile make_file(const std::string& name, double level, const std::vector<float>& act,
                   float env_reward, const std::vector<int>& lengths) {
  DemoFile f;
  f.path = name;
  f.provenance.env_id = "";
  f.provenance.noise_model = "normal";
  f.provenance.noise_level = level;
  DemoData& d = f.data;
  d.obs_dim = 2;
  d.act_dim = 1;
  size_t row = 0;
  for (int len : lengths)
    for (int t = 0; t < len; ++t, ++row) {
      d.states.push_back(static_cast<float>(10 * row));  // next state - state = 10 within episodes
      d.states.push_back(static_cast<float>(level));
      d.actions.push_back(act.at(row));
      d.masks.push_back(t + 1 == len ? 0.0f : 1.0f);
      d.rewards.push_back(env_reward);
    }
  return f;
}

Demonstrations three_demonstrators() {
  std::vector<DemoFile> files;
  // levels 0.1, 0.5, 0.9: returns 2*4/2 = 4, 1*3/1 = 3, -1*2/2 = -1
  files.push_back(make_file("a_0.1.h5", 0.1, {3, 1, 2, 2}, 2.0f, {2, 2}));
  files.push_back(make_file("b_0.5.h5", 0.5, {1, 2, 3}, 1.0f, {3}));
  files.push_back(make_file("c_0.9.h5", 0.9, {-1, 0}, -1.0f, {1, 1}));
  DemoLoadOptions o;
  o.check_env_id = false;
  return Demonstrations::from_files(std::move(files), o);
}

at::Tensor first_action(const TransitionBatch& b) { return b.act.select(1, 0).clone(); }

TEST(DemoScoring, MeansSpreadsAndReturnsPerDemonstrator) {
  const Demonstrations demos = three_demonstrators();
  FunctionReward r(first_action);
  const DemoScoring s = score_demonstrators(r, demos);
  ASSERT_EQ(s.demonstrators.size(), 3u);
  const double mean[] = {2.0, 2.0, -0.5};
  const double sd[] = {std::sqrt(0.5), std::sqrt(2.0 / 3.0), 0.5};  // population sd
  const double ret[] = {4.0, 3.0, -1.0};
  const int64_t rows[] = {4, 3, 2}, episodes[] = {2, 1, 2};
  for (int k = 0; k < 3; ++k) {
    const auto& d = s.demonstrators[static_cast<size_t>(k)];
    EXPECT_EQ(d.info.k, k);
    EXPECT_EQ(d.info.rows, rows[k]);
    EXPECT_EQ(d.info.episodes, episodes[k]);
    EXPECT_NEAR(d.reward_mean, mean[k], 1e-6) << k;
    EXPECT_NEAR(d.reward_sd, sd[k], 1e-6) << k;
    EXPECT_NEAR(d.info.mean_return, ret[k], 1e-6) << k;
    EXPECT_EQ(d.info.noise_model, "normal");
  }
  EXPECT_NEAR(s.demonstrators[1].info.noise_level, 0.5, 1e-12);
  // means 2, 2, -0.5 (a tie) against returns 4, 3, -1: ranks (2.5, 2.5, 1) and (3, 2, 1)
  EXPECT_NEAR(s.spearman_return, 0.8660254, 1e-6);
  EXPECT_NEAR(s.spearman_noise, 0.8660254, 1e-6);
}

TEST(DemoScoring, RankCorrelationFollowsTheReward) {
  const Demonstrations demos = three_demonstrators();
  // the env reward itself ranks them as their returns do; its negative the other way round
  FunctionReward same([](const TransitionBatch& b) { return b.obs.select(1, 1).neg(); });
  FunctionReward reversed([](const TransitionBatch& b) { return b.obs.select(1, 1).clone(); });
  EXPECT_NEAR(score_demonstrators(same, demos).spearman_return, 1.0, 1e-12);
  EXPECT_NEAR(score_demonstrators(reversed, demos).spearman_return, -1.0, 1e-12);
  EXPECT_NEAR(score_demonstrators(reversed, demos).spearman_noise, -1.0, 1e-12);
  // a constant reward ranks nothing
  FunctionReward flat([](const TransitionBatch& b) { return at::ones({b.obs.size(0)}); });
  EXPECT_TRUE(std::isnan(score_demonstrators(flat, demos).spearman_return));
}

TEST(DemoScoring, BatchesCarryNextStatesEpisodeEndsAndIds) {
  const Demonstrations demos = three_demonstrators();
  // within an episode next_obs - obs = 10; at its last row the next state is not recorded
  // (truncated 1, next_obs the row's own state); ids say the demonstrator
  FunctionReward r([](const TransitionBatch& b) {
    const at::Tensor step = (b.next_obs - b.obs).select(1, 0);
    return step + 100.0 * b.truncated + 1000.0 * b.ids.to(at::kFloat) + 1e4 * b.terminated;
  });
  // rows: a: 10, 100 | 10, 100; b: 10, 10, 100; c: 100, 100
  for (int64_t chunk : {1, 2, 4096}) {
    const DemoScoring s = score_demonstrators(r, demos, chunk);
    EXPECT_NEAR(s.demonstrators[0].reward_mean, 55.0, 1e-4) << chunk;
    EXPECT_NEAR(s.demonstrators[1].reward_mean, 1000.0 + 40.0, 1e-4) << chunk;
    EXPECT_NEAR(s.demonstrators[2].reward_mean, 2000.0 + 100.0, 1e-4) << chunk;
  }
}

TEST(DemoScoring, ARewardOfTheWrongSizeIsAnError) {
  const Demonstrations demos = three_demonstrators();
  FunctionReward r([](const TransitionBatch&) { return at::zeros({1}); });
  try {
    score_demonstrators(r, demos);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("expected one per row"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vild
