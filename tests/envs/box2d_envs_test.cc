// tests of the Box2D envs (LunarLanderContinuous-v2, BipedalWalker-v2) and their heuristics
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/box2d/bipedal_walker.h"
#include "envs/box2d/heuristics.h"
#include "envs/box2d/lunar_lander.h"
#include "envs/registry.h"
#include "envs/rng.h"

namespace vild::envs {
namespace {

constexpr const char* kLunar = "LunarLanderContinuous-v2";
constexpr const char* kBipedal = "BipedalWalker-v2";

struct Rollout {
  std::vector<float> obs;  // every observation, reset first
  std::vector<double> rewards;
  StepResult last;
  int steps = 0;
  double ret = 0.0;
};

// runs one episode (or max_steps steps) with actions from `policy(obs, act, t)`
template <typename Policy>
Rollout rollout(Env& env, uint64_t seed, Policy policy, int max_steps = 1 << 30) {
  const int od = env.spec().obs_dim, ad = env.spec().act_dim;
  Rollout r;
  std::vector<float> obs(od), act(ad);
  env.reset(obs.data(), seed);
  r.obs.insert(r.obs.end(), obs.begin(), obs.end());
  while (r.steps < max_steps) {
    policy(obs.data(), act.data(), r.steps);
    r.last = env.step(act.data(), obs.data());
    ++r.steps;
    r.ret += r.last.reward;
    r.rewards.push_back(r.last.reward);
    r.obs.insert(r.obs.end(), obs.begin(), obs.end());
    if (r.last.terminated || r.last.truncated) break;
  }
  return r;
}

// a fixed pseudo-random action sequence in [-1, 1] (its own stream, independent of the env's)
std::vector<float> random_actions(uint64_t seed, int n) {
  NumpyRandom rng;
  rng.seed_gym(seed);
  std::vector<float> a(static_cast<size_t>(n));
  for (float& x : a) x = static_cast<float>(rng.uniform(-1.0, 1.0));
  return a;
}

struct MeanStd {
  double mean = 0.0, std = 0.0;
};
MeanStd mean_std(const std::vector<double>& x) {
  MeanStd m;
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(x.size());
  for (double v : x) m.std += (v - m.mean) * (v - m.mean);
  m.std = std::sqrt(m.std / static_cast<double>(x.size()));
  return m;
}

// ---------------------------------------------------------------------------------------------
// registry and specs (env_dims.tsv)

TEST(Box2dEnvs, RegisteredInOrderWithSpecs) {
  const auto ids = registered_env_ids();
  const auto lunar = std::find(ids.begin(), ids.end(), kLunar);
  const auto bipedal = std::find(ids.begin(), ids.end(), kBipedal);
  ASSERT_NE(lunar, ids.end());
  ASSERT_NE(bipedal, ids.end());
  EXPECT_LT(lunar - ids.begin(), bipedal - ids.begin());

  const EnvSpec& l = env_spec(kLunar);
  EXPECT_EQ(l.obs_dim, 8);
  EXPECT_EQ(l.act_dim, 2);
  EXPECT_EQ(l.act_low, std::vector<float>({-1.f, -1.f}));
  EXPECT_EQ(l.act_high, std::vector<float>({1.f, 1.f}));
  EXPECT_EQ(l.max_episode_steps, 1000);
  EXPECT_DOUBLE_EQ(l.dt, 0.02);
  EXPECT_EQ(l.frame_skip, 1);
  EXPECT_EQ(l.backend, "box2d");
  EXPECT_DOUBLE_EQ(l.reward_threshold, 200.0);

  const EnvSpec& b = env_spec(kBipedal);
  EXPECT_EQ(b.obs_dim, 24);
  EXPECT_EQ(b.act_dim, 4);
  EXPECT_EQ(b.act_low, std::vector<float>(4, -1.f));
  EXPECT_EQ(b.act_high, std::vector<float>(4, 1.f));
  EXPECT_EQ(b.max_episode_steps, 1600);
  EXPECT_DOUBLE_EQ(b.dt, 0.02);
  EXPECT_EQ(b.frame_skip, 1);
  EXPECT_EQ(b.backend, "box2d");
  EXPECT_DOUBLE_EQ(b.reward_threshold, 300.0);

  EXPECT_NE(dynamic_cast<LunarLander*>(make_env(kLunar).get()), nullptr);
  EXPECT_NE(dynamic_cast<BipedalWalker*>(make_env(kBipedal).get()), nullptr);
}

TEST(Box2dEnvs, StepBeforeResetThrows) {
  float obs[24] = {}, act[4] = {};
  EXPECT_THROW(make_env(kLunar)->step(act, obs), std::logic_error);
  EXPECT_THROW(make_env(kBipedal)->step(act, obs), std::logic_error);
}

TEST(Box2dEnvs, NanActionThrowsNamingTheIndex) {
  for (const char* id : {kLunar, kBipedal}) {
    auto env = make_env(id);
    float obs[24], act[4] = {0.f, 0.f, 0.f, 0.f};
    env->reset(obs, 1);
    act[1] = std::numeric_limits<float>::quiet_NaN();
    try {
      env->step(act, obs);
      ADD_FAILURE() << id << ": NaN action did not throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("action[1]"), std::string::npos) << e.what();
    }
  }
}

// out-of-range actions behave exactly like their clipped values
TEST(Box2dEnvs, ActionsAreClipped) {
  for (const char* id : {kLunar, kBipedal}) {
    auto env_a = make_env(id), env_b = make_env(id);
    const int ad = env_a->spec().act_dim;
    const auto raw = random_actions(7, 200 * ad);
    auto big = [&](const float*, float* act, int t) {
      for (int j = 0; j < ad; ++j) act[j] = 3.f * raw[static_cast<size_t>(t * ad + j)];
    };
    auto clipped = [&](const float*, float* act, int t) {
      for (int j = 0; j < ad; ++j)
        act[j] = std::clamp(3.f * raw[static_cast<size_t>(t * ad + j)], -1.f, 1.f);
    };
    const Rollout a = rollout(*env_a, 3, big, 200);
    const Rollout b = rollout(*env_b, 3, clipped, 200);
    EXPECT_EQ(a.obs, b.obs) << id;
    EXPECT_EQ(a.rewards, b.rewards) << id;
  }
}

TEST(Box2dEnvs, DeterministicPerSeed) {
  for (const char* id : {kLunar, kBipedal}) {
    auto env_a = make_env(id), env_b = make_env(id);
    const int ad = env_a->spec().act_dim;
    const auto raw = random_actions(11, 300 * ad);
    auto policy = [&](const float*, float* act, int t) {
      for (int j = 0; j < ad; ++j) act[j] = raw[static_cast<size_t>(t * ad + j)];
    };
    const Rollout a = rollout(*env_a, 5, policy, 300);
    const Rollout b = rollout(*env_b, 5, policy, 300);
    EXPECT_EQ(a.obs, b.obs) << id;
    EXPECT_EQ(a.rewards, b.rewards) << id;
    // the same instance again after other episodes (fresh world per episode)
    rollout(*env_a, 6, policy, 50);
    const Rollout c = rollout(*env_a, 5, policy, 300);
    EXPECT_EQ(a.obs, c.obs) << id;
    EXPECT_EQ(a.rewards, c.rewards) << id;
    // another seed gives another episode
    const Rollout d = rollout(*env_b, 8, policy, 300);
    EXPECT_NE(a.obs, d.obs) << id;
  }
}

// ---------------------------------------------------------------------------------------------
// LunarLanderContinuous-v2

TEST(LunarLanderContinuous, ResetObservationLayout) {
  LunarLander env;
  float obs[8];
  for (uint64_t seed = 0; seed < 10; ++seed) {
    env.reset(obs, seed);
    const auto pos = env.lander_position();
    EXPECT_DOUBLE_EQ(env.helipad_y(), 400.0 / 30.0 / 4.0);
    // s0, s1: body origin relative to the pad, both divided by W/2 = 10 (gym 0.10.5)
    EXPECT_NEAR(obs[0], (pos[0] - 10.0) / 10.0, 1e-6);
    EXPECT_NEAR(obs[1], (pos[1] - (env.helipad_y() + 18.0 / 30.0)) / 10.0, 1e-6);
    EXPECT_LT(std::abs(obs[0]), 0.02) << "one step from x = 10";
    EXPECT_GT(obs[1], 0.90) << "one step from y = 13.33: (13.33 - 3.93) / 10 = 0.94";
    EXPECT_LT(obs[1], 0.95);
    // the initial random force (|F| <= 1000 N for one 0.02 s step on ~4.96 kg) sets the velocity
    EXPECT_LT(std::abs(obs[2]), 1.0);
    EXPECT_LT(std::abs(obs[3]), 1.0);
    EXPECT_LT(std::abs(obs[4]), 0.05);
    EXPECT_LT(std::abs(obs[5]), 1.0);
    EXPECT_EQ(obs[6], 0.f);
    EXPECT_EQ(obs[7], 0.f);
    EXPECT_FALSE(env.game_over());
    EXPECT_TRUE(env.lander_awake());
  }
}

// draw order (env_spec 10.8): 12 terrain heights, 2 force components, 2 dispersions (the reset's
// internal step), then 2 dispersions per step whether or not an engine fires
TEST(LunarLanderContinuous, RngConsumption) {
  LunarLander env;
  float obs[8];
  env.reset(obs, 42);
  NumpyRandom ref;
  ref.seed_gym(42);
  for (int i = 0; i < 12 + 2 + 2; ++i) ref.random_sample();
  EXPECT_EQ(env.rng().to_string(), ref.to_string());
  const float actions[3][2] = {{0.f, 0.f}, {1.f, 0.f}, {0.3f, -0.9f}};
  for (const auto& a : actions) {
    env.step(a, obs);
    ref.random_sample();
    ref.random_sample();
    EXPECT_EQ(env.rng().to_string(), ref.to_string());
  }
}

TEST(LunarLanderContinuous, ZeroActionCrashGivesMinus100) {
  LunarLander env;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const Rollout r = rollout(env, seed, [](const float*, float* a, int) { a[0] = a[1] = 0.f; });
    EXPECT_TRUE(r.last.terminated) << "seed " << seed;
    EXPECT_FALSE(r.last.truncated);
    EXPECT_TRUE(env.game_over()) << "the lander body touched the ground";
    EXPECT_EQ(r.last.reward, -100.0);
    EXPECT_LT(r.steps, 200);
  }
}

// the heuristic told it is 1.5 further right than it is flies out through the left edge
TEST(LunarLanderContinuous, OutOfBoundsGivesMinus100) {
  LunarLander env;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Rollout r = rollout(env, seed, [](const float* obs, float* a, int) {
      float o[8];
      std::copy(obs, obs + 8, o);
      o[0] += 1.5f;
      lunar_lander_heuristic(o, a);
    });
    const float s0 = r.obs[r.obs.size() - 8];
    EXPECT_TRUE(r.last.terminated) << "seed " << seed;
    EXPECT_FALSE(env.game_over());
    EXPECT_LE(s0, -1.f);
    EXPECT_EQ(r.last.reward, -100.0);
    // every earlier step was in bounds
    for (size_t t = 0; t + 1 < r.obs.size() / 8; ++t) EXPECT_LT(std::abs(r.obs[8 * t]), 1.f);
  }
}

// the heuristic told it is 5 m lower than it is hovers until the time limit
TEST(LunarLanderContinuous, TruncatedAt1000Steps) {
  LunarLander env;
  const Rollout r = rollout(env, 1, [](const float* obs, float* a, int) {
    float o[8];
    std::copy(obs, obs + 8, o);
    o[1] -= 0.5f;
    lunar_lander_heuristic(o, a);
  });
  EXPECT_EQ(r.steps, 1000);
  EXPECT_EQ(env.elapsed_steps(), 1000);
  EXPECT_TRUE(r.last.truncated);
  EXPECT_FALSE(r.last.terminated);
  EXPECT_FALSE(env.game_over());
  EXPECT_TRUE(env.lander_awake());
  const float s1 = r.obs[r.obs.size() - 8 + 1];
  EXPECT_NEAR(s1, 0.4, 0.1) << "hovering about 4 m above the pad";
}

TEST(LunarLanderContinuous, HeuristicMatchesGymFormula) {
  LunarLanderHeuristic h;
  float a[2];
  // unclipped case: angle_todo = -0.02, hover_todo = 0.0775
  const float s[8] = {0.1f, 0.0f, -0.05f, -0.1f, 0.0f, 0.02f, 0.f, 0.f};
  h.act(s, a);
  EXPECT_NEAR(a[0], 0.55, 1e-6);
  EXPECT_NEAR(a[1], 0.4, 1e-6);
  // leg contact: no attitude control, only the fall speed: hover_todo = 0.05
  const float c[8] = {0.1f, 0.0f, -0.05f, -0.1f, 0.0f, 0.02f, 1.f, 0.f};
  h.act(c, a);
  EXPECT_NEAR(a[0], 0.0, 1e-6);
  EXPECT_EQ(a[1], 0.f);
  // clipping
  const float far[8] = {0.9f, 0.9f, 0.5f, 0.5f, 0.5f, 0.5f, 0.f, 0.f};
  h.act(far, a);
  EXPECT_EQ(a[0], -1.f);
  EXPECT_EQ(a[1], 1.f);
  // the double overload agrees
  const double sd[8] = {0.1, 0.0, -0.05, -0.1, 0.0, 0.02, 0.0, 0.0};
  float ad[2];
  lunar_lander_heuristic(sd, ad);
  EXPECT_NEAR(ad[0], 0.55, 1e-6);
  EXPECT_NEAR(ad[1], 0.4, 1e-6);
}

// reference_spec 7.2: the caller perturbs the angle gains per step
TEST(LunarLanderContinuous, HeuristicGainsCanBeSetPerStep) {
  LunarLanderHeuristic h;
  EXPECT_EQ(h.gains().angle_kp, 0.5);
  EXPECT_EQ(h.gains().angle_kd, 1.0);
  EXPECT_EQ(h.gains().hover_kp, 0.5);
  EXPECT_EQ(h.gains().hover_kd, 0.5);
  const float s[8] = {0.1f, 0.0f, -0.05f, -0.1f, 0.0f, 0.02f, 0.f, 0.f};
  float a[2];
  LunarLanderGains g;
  g.angle_kd = 0.5;  // angle_todo = -0.01
  h.set_gains(g);
  h.act(s, a);
  EXPECT_NEAR(a[1], 0.2, 1e-6);
  g.angle_kd = 0.0;
  g.hover_kd = 0.0;  // hover_todo = 0.0275
  h.set_gains(g);
  h.act(s, a);
  EXPECT_NEAR(a[0], 0.55 - 1.0, 1e-6);
  EXPECT_EQ(a[1], 0.f);
  g.angle_kp = std::nan("");
  EXPECT_THROW(h.set_gains(g), std::invalid_argument);
  EXPECT_EQ(h.gains().angle_kp, 0.5) << "a rejected set_gains leaves the gains unchanged";

  // per-step gain cuts as in 7.2 (Kp = max(0, 0.5 - |n1|), Kd = max(0, 1 - |n2|)), here with
  // independent N(0, sigma^2) draws instead of the OU processes: returns fall as sigma grows
  LunarLander env;
  std::vector<double> means;
  for (double sigma : {0.0, 0.3, 1.0}) {
    NumpyRandom noise;
    noise.seed_gym(3);
    std::vector<double> returns;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      const Rollout r = rollout(env, seed, [&](const float* obs, float* act, int) {
        LunarLanderGains p;
        p.angle_kp = std::max(0.0, 0.5 - std::abs(sigma * noise.randn()));
        p.angle_kd = std::max(0.0, 1.0 - std::abs(sigma * noise.randn()));
        h.set_gains(p);
        h.act(obs, act);
      });
      returns.push_back(r.ret);
    }
    const MeanStd m = mean_std(returns);
    std::printf("[ LunarLander heuristic, gain noise sigma %.1f: %.1f +- %.1f over 20 episodes ]\n",
                sigma, m.mean, m.std);
    means.push_back(m.mean);
  }
  EXPECT_GT(means[0], 200.0);
  EXPECT_LT(means[2], means[0] - 20.0);
}

// env_spec 13: 228.9 +- 33.7 over 200 episodes with the 0.10.5 normalisation
TEST(LunarLanderContinuous, HeuristicReturnOver200Episodes) {
  LunarLander env;
  auto h = make_heuristic(kLunar);
  std::vector<double> returns;
  int at_rest = 0, crashed = 0, steps = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    h->reset();
    const Rollout r =
        rollout(env, seed, [&](const float* obs, float* act, int) { h->act(obs, act); });
    ASSERT_TRUE(r.last.terminated || r.last.truncated);
    if (r.last.terminated && r.last.reward == 100.0) {
      ++at_rest;
      EXPECT_FALSE(env.lander_awake());
    }
    if (env.game_over()) ++crashed;
    for (float v : r.obs) ASSERT_TRUE(std::isfinite(v));
    returns.push_back(r.ret);
    steps += r.steps;
  }
  const MeanStd m = mean_std(returns);
  std::printf(
      "[ LunarLanderContinuous-v2 heuristic: %.1f +- %.1f over 200 episodes (seeds 0..199), %d at "
      "rest (+100), %d with a body contact, %.0f steps/episode; env_spec 13: 228.9 +- 33.7 ]\n",
      m.mean, m.std, at_rest, crashed, steps / 200.0);
  EXPECT_GT(m.mean, 200.0);
  EXPECT_LT(m.mean, 260.0);
  EXPECT_GE(at_rest, 180);
}

// ---------------------------------------------------------------------------------------------
// BipedalWalker-v2

TEST(BipedalWalker, ResetObservationLayout) {
  BipedalWalker env;
  float obs[24];
  for (uint64_t seed = 0; seed < 5; ++seed) {
    env.reset(obs, seed);
    const auto pos = env.hull_position();
    // the hull starts at (4.667, 5.6); the hip anchors start 0.53 m apart, so the first step pulls
    // the legs down onto the pad and lifts the hull slightly (as in gym)
    EXPECT_NEAR(pos[0], 14.0 / 30.0 * 20 / 2, 0.05);
    EXPECT_NEAR(pos[1], 5.6, 0.15);
    EXPECT_LT(std::abs(obs[0]), 0.05) << "hull angle";
    EXPECT_LT(std::abs(obs[1]), 0.1);
    EXPECT_LT(std::abs(obs[2]), 0.1) << "|F| <= 5 N for one step";
    EXPECT_LT(std::abs(obs[3]), 0.1);
    for (int leg = 0; leg < 2; ++leg) {
      const float* o = obs + 4 + 5 * leg;
      EXPECT_GE(o[0], -0.8f - 0.1f) << "hip angle within its limits (plus solver slack)";
      EXPECT_LE(o[0], 1.1f + 0.1f);
      EXPECT_GE(o[2], -1.6f + 1.f - 0.1f) << "knee angle + 1 within its limits (plus slack)";
      EXPECT_LE(o[2], -0.1f + 1.f + 0.1f);
      EXPECT_TRUE(o[4] == 0.f || o[4] == 1.f) << "lower-leg contact flag";
    }
    // the first lidar ray points straight down at the flat start pad
    EXPECT_NEAR(obs[14], (pos[1] - 400.0 / 30.0 / 4.0) / (160.0 / 30.0), 1e-4);
    for (int k = 14; k < 24; ++k) {
      EXPECT_GT(obs[k], 0.f);
      EXPECT_LE(obs[k], 1.f);
    }
    EXPECT_FALSE(env.game_over());
  }
}

// the terrain, its draws (uniform for i > 20 on non-oneshot points, randint(5, 10) at each counter
// expiry), the 110 cloud draws and the hull force, re-derived here from env_spec 11.2 and 11.9
TEST(BipedalWalker, TerrainAndRngConsumption) {
  BipedalWalker env;
  float obs[24];
  for (uint64_t seed : {0u, 1u, 123u}) {
    env.reset(obs, seed);
    NumpyRandom ref;
    ref.seed_gym(seed);
    const double height = 400.0 / 30.0 / 4.0, step = 14.0 / 30.0;
    double velocity = 0.0, y = height;
    int counter = 20;
    bool oneshot = false;
    std::vector<double> ys;
    for (int i = 0; i < 200; ++i) {
      if (!oneshot) {
        velocity = 0.8 * velocity + 0.01 * ((height - y) > 0 ? 1 : ((height - y) < 0 ? -1 : 0));
        if (i > 20) velocity += ref.uniform(-1, 1) / 30.0;
        y += velocity;
      }
      oneshot = false;
      ys.push_back(y);
      if (--counter == 0) {
        counter = static_cast<int>(ref.randint(5, 10));
        oneshot = true;
      }
    }
    for (int k = 0; k < 110; ++k) ref.random_sample();  // clouds
    ref.random_sample();                                // hull force
    EXPECT_EQ(env.rng().to_string(), ref.to_string()) << "seed " << seed;
    ASSERT_EQ(env.terrain_y().size(), 200u);
    for (int i = 0; i < 200; ++i) {
      EXPECT_EQ(env.terrain_y()[static_cast<size_t>(i)], ys[static_cast<size_t>(i)]);
      EXPECT_EQ(env.terrain_x()[static_cast<size_t>(i)], i * step);
    }
    for (int i = 0; i <= 20; ++i) EXPECT_EQ(env.terrain_y()[static_cast<size_t>(i)], height);
    // no draws while stepping
    const std::string before = env.rng().to_string();
    const float a[4] = {0.5f, -0.5f, 1.f, 0.f};
    for (int t = 0; t < 10; ++t) env.step(a, obs);
    EXPECT_EQ(env.rng().to_string(), before);
  }
}

TEST(BipedalWalker, LidarRange) {
  BipedalWalker env;
  float obs[24];
  env.reset(obs, 2);
  // at reset every ray that reaches the flat start pad (y = 3.333 for x <= 9.33) reads the exact
  // geometric fraction; the flatter rays miss and read 1
  const auto pos = env.hull_position();
  const double pad_y = static_cast<double>(static_cast<float>(400.0 / 30.0 / 4.0));
  const double range = 160.0 / 30.0;
  int hits = 0, misses = 0;
  for (int k = 0; k < 10; ++k) {
    const double ang = 0.15 * k;
    const double frac = (pos[1] - pad_y) / (std::cos(ang) * range);
    const double hit_x = pos[0] + std::tan(ang) * (pos[1] - pad_y);
    if (frac < 1.0 && hit_x < 9.0) {
      EXPECT_NEAR(obs[14 + k], frac, 1e-4) << "ray " << k;
      ++hits;
    } else if (pos[1] - std::cos(ang) * range > pad_y + 0.3) {
      EXPECT_EQ(obs[14 + k], 1.f) << "ray " << k;
      ++misses;
    }
  }
  EXPECT_GE(hits, 6);
  EXPECT_GE(misses, 1);
  // over a walking episode every reading stays in [0, 1]
  BipedalWalkerHeuristic h;
  float mn = 1.f;
  const Rollout r = rollout(
      env, 2, [&](const float* o, float* a, int) { h.act(o, a); }, 800);
  for (size_t t = 0; t < r.obs.size() / 24; ++t)
    for (int k = 14; k < 24; ++k) {
      const float v = r.obs[24 * t + static_cast<size_t>(k)];
      ASSERT_GE(v, 0.f);
      ASSERT_LE(v, 1.f);
      mn = std::min(mn, v);
    }
  EXPECT_LT(mn, 0.5f);
}

// env_spec 13: the zero action falls, -92 after 122 steps
TEST(BipedalWalker, ZeroActionFallsWithMinus100) {
  BipedalWalker env;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Rollout r =
        rollout(env, seed, [](const float*, float* a, int) { std::fill(a, a + 4, 0.f); });
    std::printf("[ BipedalWalker-v2 zero action, seed %d: return %.2f after %d steps ]\n",
                static_cast<int>(seed), r.ret, r.steps);
    EXPECT_TRUE(r.last.terminated);
    EXPECT_TRUE(env.game_over()) << "the hull touched the ground";
    EXPECT_EQ(r.last.reward, -100.0);
    EXPECT_NEAR(r.ret, -92.0, 3.0);
    EXPECT_GT(r.steps, 60);
    EXPECT_LT(r.steps, 200);
  }
}

TEST(BipedalWalker, HeuristicStateMachine) {
  BipedalWalkerHeuristic h;
  EXPECT_EQ(h.env_id(), kBipedal);
  const float junk[24] = {0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 1.f, 0.3f, 0.3f, 0.3f};
  float a[4] = {9.f, 9.f, 9.f, 9.f};
  h.act(junk, a);  // gym steps zeros before reading any observation
  EXPECT_EQ(std::vector<float>(a, a + 4), std::vector<float>(4, 0.f));
  h.act(junk, a);
  for (float v : a) {
    EXPECT_GE(v, -1.f);
    EXPECT_LE(v, 1.f);
  }
  EXPECT_NE(std::vector<float>(a, a + 4), std::vector<float>(4, 0.f));
  // a walk visits every phase and swaps the legs
  BipedalWalker env;
  h.reset();
  EXPECT_EQ(h.phase(), BipedalWalkerHeuristic::Phase::kStayOnOneLeg);
  bool seen[4] = {}, swapped = false;
  rollout(
      env, 0,
      [&](const float* o, float* act, int) {
        h.act(o, act);
        seen[static_cast<int>(h.phase())] = true;
        swapped = swapped || h.moving_leg() == 1;
      },
      400);
  EXPECT_TRUE(seen[1] && seen[2] && seen[3]);
  EXPECT_TRUE(swapped);
  // reset() restarts the episode state
  h.reset();
  h.act(junk, a);
  EXPECT_EQ(std::vector<float>(a, a + 4), std::vector<float>(4, 0.f));
  EXPECT_EQ(h.moving_leg(), 0);
}

// env_spec 13: 103.8 +- 126.9 over 100 episodes (gym reference on Box2D 2.3.10: 110 +- 131)
TEST(BipedalWalker, HeuristicReturnOver100Episodes) {
  BipedalWalker env;
  auto h = make_heuristic(kBipedal);
  std::vector<double> returns;
  int fell = 0, finished = 0, timed_out = 0;
  const double finish_x = (200 - 10) * 14.0 / 30.0;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    h->reset();
    const Rollout r =
        rollout(env, seed, [&](const float* obs, float* act, int) { h->act(obs, act); });
    returns.push_back(r.ret);
    // every episode ends in exactly one of three ways
    if (r.last.truncated) {
      ++timed_out;
      EXPECT_EQ(r.steps, 1600);
      EXPECT_FALSE(r.last.terminated);
      EXPECT_FALSE(env.game_over());
    } else if (env.game_over()) {
      ++fell;
      EXPECT_TRUE(r.last.terminated);
      EXPECT_EQ(r.last.reward, -100.0);
    } else {
      ++finished;
      EXPECT_TRUE(r.last.terminated);
      EXPECT_GT(env.hull_position()[0], finish_x);
      EXPECT_GT(r.last.reward, -100.0) << "no penalty and no bonus at the finish";
    }
  }
  const MeanStd m = mean_std(returns);
  std::printf(
      "[ BipedalWalker-v2 heuristic: %.1f +- %.1f over 100 episodes (seeds 0..99): %d fell, %d "
      "reached the end, %d timed out; env_spec 13: 103.8 +- 126.9 ]\n",
      m.mean, m.std, fell, finished, timed_out);
  // the standard error of the mean is ~13
  EXPECT_GT(m.mean, 50.0);
  EXPECT_LT(m.mean, 160.0);
  EXPECT_GE(finished + timed_out, 10);
}

TEST(Box2dEnvs, MakeHeuristic) {
  EXPECT_EQ(make_heuristic(kLunar)->env_id(), kLunar);
  EXPECT_EQ(make_heuristic(kBipedal)->env_id(), kBipedal);
  EXPECT_TRUE(has_heuristic(kLunar));
  EXPECT_FALSE(has_heuristic("Pendulum-v0"));
  try {
    make_heuristic("Pendulum-v0");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("Pendulum-v0"), std::string::npos) << msg;
    EXPECT_NE(msg.find(kLunar), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace vild::envs
