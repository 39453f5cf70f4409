// the contract every registered env must keep, plus the seeding test vectors of gym 0.10.5
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "envs/classic/pendulum.h"
#include "envs/registry.h"
#include "envs/rng.h"

namespace vild::envs {
namespace {

// ---- seeding ----

TEST(NumpyRandom, GymSeedZeroMatchesPython) {
  // gym.utils.seeding.np_random(0): key [0x20a0bc31, 0x1278eb94], first random_sample
  const auto key = gym_seed_key(0);
  ASSERT_EQ(key.size(), 2u);
  EXPECT_EQ(key[0], 0x20a0bc31u);
  EXPECT_EQ(key[1], 0x1278eb94u);
  NumpyRandom rng;
  rng.seed_gym(0);
  EXPECT_DOUBLE_EQ(rng.random_sample(), 0.054360056250783217);
}

TEST(NumpyRandom, Sha512KnownAnswer) {
  // FIPS 180-2 test vector for "abc"
  const auto d = sha512("abc");
  EXPECT_EQ(d[0], 0xdd);
  EXPECT_EQ(d[1], 0xaf);
  EXPECT_EQ(d[63], 0x9f);
}

TEST(NumpyRandom, StateRoundTrip) {
  NumpyRandom a;
  a.seed_gym(7);
  a.randn();  // leaves a cached gaussian
  NumpyRandom b;
  b.from_string(a.to_string());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.randn(), b.randn());
  EXPECT_EQ(a.randint(5, 10), b.randint(5, 10));
  EXPECT_THROW(b.from_string("garbage"), std::invalid_argument);
}

TEST(NumpyRandom, RandintRange) {
  NumpyRandom r;
  r.seed_gym(3);
  for (int i = 0; i < 1000; ++i) {
    const auto v = r.randint(5, 10);
    EXPECT_GE(v, 5);
    EXPECT_LT(v, 10);
  }
}

TEST(Pendulum, ResetMatchesGymSeedZero) {
  // gym 0.10.5: env.seed(0); env.reset() -> theta -2.8000383468574164, theta_dot 0.93078187448464078
  Pendulum env;
  float obs[3];
  env.reset(obs, 0);
  EXPECT_DOUBLE_EQ(env.theta(), -2.8000383468574164);
  EXPECT_DOUBLE_EQ(env.theta_dot(), 0.93078187448464078);
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(std::cos(-2.8000383468574164)));
}

TEST(Pendulum, DynamicsAndCostV0Order) {
  Pendulum env;
  float obs[3];
  env.reset(obs, 1);
  env.set_state(0.5, 7.9, obs);
  const float a = 5.f;  // clipped to 2
  const auto r = env.step(&a, obs);
  const double u = 2.0, th = 0.5, thdot = 7.9;
  const double cost = th * th + 0.1 * thdot * thdot + 0.001 * u * u;
  EXPECT_NEAR(r.reward, -cost, 1e-12);
  double nthdot = thdot + (-3 * 10.0 / 2 * std::sin(th + M_PI) + 3.0 * u) * 0.05;
  const double nth = th + nthdot * 0.05;  // unclipped velocity moves the angle (v0)
  nthdot = std::min(8.0, nthdot);
  EXPECT_NEAR(env.theta(), nth, 1e-12);
  EXPECT_NEAR(env.theta_dot(), nthdot, 1e-12);
}

TEST(Registry, UnknownIdNamesKnownIds) {
  try {
    make_env("NoSuchEnv-v0");
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("NoSuchEnv-v0"), std::string::npos);
    EXPECT_NE(msg.find("Pendulum-v0"), std::string::npos);
  }
}

// ---- the contract, over every registered env ----

class EnvContract : public ::testing::TestWithParam<std::string> {};

std::vector<float> random_action(NumpyRandom& rng, const EnvSpec& s) {
  std::vector<float> a(static_cast<size_t>(s.act_dim));
  for (int i = 0; i < s.act_dim; ++i)
    a[i] = static_cast<float>(rng.uniform(s.act_low[i], s.act_high[i]));
  return a;
}

TEST_P(EnvContract, SpecIsConsistent) {
  auto env = make_env(GetParam());
  const auto& s = env->spec();
  EXPECT_EQ(s.id, GetParam());
  EXPECT_GT(s.obs_dim, 0);
  EXPECT_GT(s.act_dim, 0);
  ASSERT_EQ(static_cast<int>(s.act_low.size()), s.act_dim);
  ASSERT_EQ(static_cast<int>(s.act_high.size()), s.act_dim);
  for (int i = 0; i < s.act_dim; ++i) EXPECT_LT(s.act_low[i], s.act_high[i]);
  EXPECT_GT(s.max_episode_steps, 0);
  EXPECT_GT(s.dt, 0.0);
  EXPECT_EQ(&env_spec(GetParam()) != nullptr, true);
}

TEST_P(EnvContract, SameSeedSameTrajectory) {
  auto a = make_env(GetParam());
  auto b = make_env(GetParam());
  const auto& s = a->spec();
  std::vector<float> oa(s.obs_dim), ob(s.obs_dim);
  a->reset(oa.data(), 123);
  b->reset(ob.data(), 123);
  EXPECT_EQ(oa, ob);
  NumpyRandom ra, rb;
  ra.seed_gym(5);
  rb.seed_gym(5);
  for (int t = 0; t < 100; ++t) {
    const auto act_a = random_action(ra, s), act_b = random_action(rb, s);
    const auto r1 = a->step(act_a.data(), oa.data());
    const auto r2 = b->step(act_b.data(), ob.data());
    ASSERT_EQ(oa, ob) << "step " << t;
    ASSERT_EQ(r1.reward, r2.reward);
    ASSERT_EQ(r1.terminated, r2.terminated);
    if (r1.terminated || r1.truncated) {
      a->reset(oa.data());
      b->reset(ob.data());
      ASSERT_EQ(oa, ob);
    }
  }
  // a different seed gives a different start
  a->reset(oa.data(), 124);
  b->reset(ob.data(), 123);
  EXPECT_NE(oa, ob);
}

TEST_P(EnvContract, FiniteObservationsAndTruncationAtLimit) {
  auto env = make_env(GetParam());
  const auto& s = env->spec();
  std::vector<float> obs(s.obs_dim);
  env->reset(obs.data(), 1);
  std::vector<float> zero(static_cast<size_t>(s.act_dim), 0.f);
  // zero action until the episode ends: it ends by termination or exactly at the limit
  int t = 0;
  StepResult r;
  do {
    r = env->step(zero.data(), obs.data());
    ++t;
    for (float v : obs) ASSERT_TRUE(std::isfinite(v)) << "step " << t;
    ASSERT_TRUE(std::isfinite(r.reward));
    ASSERT_FALSE(r.terminated && r.truncated);
    if (!r.terminated) {
      ASSERT_EQ(r.truncated, t == s.max_episode_steps) << "step " << t;
    }
  } while (!r.terminated && !r.truncated && t < s.max_episode_steps + 5);
  EXPECT_LE(t, s.max_episode_steps);
  EXPECT_EQ(env->elapsed_steps(), t);
  // reset restarts the counter
  env->reset(obs.data());
  EXPECT_EQ(env->elapsed_steps(), 0);
}

TEST_P(EnvContract, RandomActionsStayFinite) {
  auto env = make_env(GetParam());
  const auto& s = env->spec();
  std::vector<float> obs(s.obs_dim);
  env->reset(obs.data(), 2);
  NumpyRandom rng;
  rng.seed_gym(9);
  for (int t = 0; t < 300; ++t) {
    const auto a = random_action(rng, s);
    const auto r = env->step(a.data(), obs.data());
    for (float v : obs) ASSERT_TRUE(std::isfinite(v));
    if (r.terminated || r.truncated) env->reset(obs.data());
  }
  EXPECT_EQ(env->unstable_count(), 0);
}

INSTANTIATE_TEST_SUITE_P(AllEnvs, EnvContract, ::testing::ValuesIn(registered_env_ids()),
                         [](const auto& p) {
                           std::string n = p.param;
                           for (auto& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
}  // namespace vild::envs
