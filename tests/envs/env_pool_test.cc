// EnvPool: batched stepping equals a sequential loop, auto-reset, errors surface from step()
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "envs/env_pool.h"
#include "envs/registry.h"
#include "envs/thread_pool.h"

namespace vild::envs {
namespace {

std::vector<float> actions_for(int step, int n, const EnvSpec& s) {
  std::vector<float> a(static_cast<size_t>(n) * s.act_dim);
  for (size_t i = 0; i < a.size(); ++i) {
    const double u = std::sin(0.37 * step + 1.3 * static_cast<double>(i));
    a[i] = static_cast<float>(s.act_low[i % s.act_dim] +
                              (u + 1) / 2 * (s.act_high[i % s.act_dim] - s.act_low[i % s.act_dim]));
  }
  return a;
}

// the same envs stepped one by one, with gym's seed + i and auto-reset
struct Sequential {
  std::vector<std::unique_ptr<Env>> envs;
  std::vector<float> obs, final_obs;
  std::vector<float> reward;
  std::vector<uint8_t> done;
  Sequential(const std::string& id, int n, uint64_t seed) {
    for (int i = 0; i < n; ++i) envs.push_back(make_env(id));
    const int od = envs[0]->spec().obs_dim;
    obs.resize(static_cast<size_t>(n) * od);
    final_obs.resize(obs.size());
    reward.resize(n);
    done.resize(n);
    for (int i = 0; i < n; ++i) envs[i]->reset(obs.data() + i * od, seed + i);
  }
  void step(const float* act) {
    const int od = envs[0]->spec().obs_dim, ad = envs[0]->spec().act_dim;
    for (size_t i = 0; i < envs.size(); ++i) {
      auto r = envs[i]->step(act + i * ad, obs.data() + i * od);
      reward[i] = static_cast<float>(r.reward);
      done[i] = r.terminated || r.truncated;
      if (done[i]) {
        std::copy_n(obs.data() + i * od, od, final_obs.data() + i * od);
        envs[i]->reset(obs.data() + i * od);
      }
    }
  }
};

class PoolVsSequential : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(PoolVsSequential, IdenticalForEveryThreadCount) {
  const auto& [id, threads] = GetParam();
  const int n = 5;
  EnvPoolOptions opts;
  opts.num_envs = n;
  opts.num_threads = threads;
  opts.seed = 42;
  EnvPool pool(id, opts);
  const auto& s = pool.spec();
  Sequential seq(id, n, 42);
  const auto& b0 = pool.reset();
  ASSERT_EQ(b0.obs, seq.obs);
  // long enough to cross a Pendulum episode end (200 steps)
  const int steps = s.max_episode_steps <= 200 ? 450 : 250;
  int dones = 0;
  for (int t = 0; t < steps; ++t) {
    const auto a = actions_for(t, n, s);
    const auto& b = pool.step(a.data());
    seq.step(a.data());
    ASSERT_EQ(b.obs, seq.obs) << "step " << t;
    ASSERT_EQ(b.reward, seq.reward) << "step " << t;
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(b.done(i), seq.done[i] != 0);
      if (b.done(i)) {
        ++dones;
        for (int j = 0; j < s.obs_dim; ++j)
          ASSERT_EQ(b.final_obs[i * s.obs_dim + j], seq.final_obs[i * s.obs_dim + j]);
      }
    }
  }
  if (s.max_episode_steps <= 200) {
    EXPECT_GE(dones, n);
  }
}

INSTANTIATE_TEST_SUITE_P(Threads, PoolVsSequential,
                         ::testing::Combine(::testing::Values("Pendulum-v0", "HalfCheetah-v2"),
                                            ::testing::Values(1, 2, 4)),
                         [](const auto& p) {
                           std::string n = std::get<0>(p.param);
                           for (auto& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n + "_t" + std::to_string(std::get<1>(p.param));
                         });

TEST(EnvPool, AutoResetKeepsFinalObservationAndEpisodeStats) {
  EnvPoolOptions opts;
  opts.num_envs = 3;
  opts.num_threads = 2;
  EnvPool pool("Pendulum-v0", opts);
  pool.reset();
  std::vector<float> zero(3, 0.f);
  std::vector<float> before;
  double ret = 0;
  for (int t = 0; t < 200; ++t) {
    before = pool.batch().obs;
    const auto& b = pool.step(zero.data());
    ret += b.reward[0];
    if (t < 199) {
      ASSERT_FALSE(b.done(0));
    } else {
      ASSERT_TRUE(b.truncated[0]);
      ASSERT_FALSE(b.terminated[0]);
      EXPECT_EQ(b.episode_length[0], 200);
      EXPECT_NEAR(b.episode_return[0], ret, 1e-3 * std::abs(ret));
      // the final observation is the successor of the last state, not the reset observation
      EXPECT_NE(b.final_obs[0], b.obs[0]);
      EXPECT_EQ(pool.env(0).elapsed_steps(), 0);
    }
  }
}

TEST(EnvPool, SaveLoadStateContinuesExactly) {
  for (const char* id : {"Pendulum-v0", "HalfCheetah-v2"}) {
    EnvPoolOptions opts;
    opts.num_envs = 3;
    opts.num_threads = 2;
    opts.seed = 11;
    EnvPool a(id, opts);
    const auto& s = a.spec();
    a.reset();
    for (int t = 0; t < 230; ++t) a.step(actions_for(t, 3, s).data());
    const std::string state = a.save_state();
    EnvPool b(id, opts);
    b.load_state(state);
    EXPECT_EQ(a.batch().obs, b.batch().obs) << id;
    for (int t = 230; t < 480; ++t) {
      const auto act = actions_for(t, 3, s);
      const auto& ba = a.step(act.data());
      const auto& bb = b.step(act.data());
      ASSERT_EQ(ba.obs, bb.obs) << id << " step " << t;
      ASSERT_EQ(ba.reward, bb.reward);
      for (int i = 0; i < 3; ++i) {
        if (ba.done(i)) {
          ASSERT_EQ(ba.episode_return[i], bb.episode_return[i]);
        }
      }
    }
    EnvPoolOptions other = opts;
    other.num_envs = 2;
    EnvPool c(id, other);
    EXPECT_THROW(c.load_state(state), std::invalid_argument);
    EXPECT_THROW(b.load_state("envpool1 garbage"), std::invalid_argument);
  }
}

TEST(EnvPool, InactiveEnvsAreNotStepped) {
  EnvPoolOptions opts;
  opts.num_envs = 2;
  EnvPool pool("Pendulum-v0", opts);
  pool.reset();
  const auto before = pool.batch().obs;
  const uint8_t active[2] = {1, 0};
  std::vector<float> a(2, 1.f);
  pool.step(a.data(), active);
  EXPECT_NE(pool.batch().obs[0], before[0]);
  EXPECT_EQ(pool.batch().obs[3], before[3]);
  EXPECT_EQ(pool.env(1).elapsed_steps(), 0);
  // reset without reseeding continues each env's stream
  const auto first = pool.reset().obs;
  const auto second = pool.reset(false).obs;
  EXPECT_NE(first, second);
  EXPECT_EQ(pool.reset(true).obs, first);
}

TEST(EnvPool, RejectsBadOptions) {
  EnvPoolOptions opts;
  opts.num_envs = 0;
  EXPECT_THROW(EnvPool("Pendulum-v0", opts), std::invalid_argument);
  opts.num_envs = 2;
  opts.num_threads = 0;
  EXPECT_THROW(EnvPool("Pendulum-v0", opts), std::invalid_argument);
  opts.num_threads = 1;
  EXPECT_THROW(EnvPool("Nope-v9", opts), std::invalid_argument);
}

// an env that throws on a chosen step, to check that errors reach the caller
class ThrowingEnv final : public Env {
 public:
  explicit ThrowingEnv(int throw_at) : Env(make_spec()), throw_at_(throw_at) {}
  static EnvSpec make_spec() {
    EnvSpec s;
    s.id = "Throwing-v0";
    s.obs_dim = 1;
    s.act_dim = 1;
    s.act_low = {-1};
    s.act_high = {1};
    s.max_episode_steps = 100;
    s.dt = 1;
    return s;
  }

 protected:
  void reset_impl(NumpyRandom&, double* obs) override { obs[0] = 0; }
  StepResult step_impl(const float*, double* obs) override {
    if (++count_ == throw_at_) throw std::runtime_error("boom at step " + std::to_string(count_));
    obs[0] = count_;
    return {};
  }

 private:
  int throw_at_, count_ = 0;
};

TEST(EnvPool, WorkerExceptionSurfacesFromStep) {
  static std::atomic<int> made{0};
  register_env("Throwing-v0", [](const EnvOptions&) {
    // the third env made throws on its 4th step
    return std::make_unique<ThrowingEnv>(made++ == 2 ? 4 : -1);
  });
  EnvPoolOptions opts;
  opts.num_envs = 4;
  opts.num_threads = 2;
  EnvPool pool("Throwing-v0", opts);
  pool.reset();
  std::vector<float> a(4, 0.f);
  for (int t = 0; t < 3; ++t) EXPECT_NO_THROW(pool.step(a.data()));
  try {
    pool.step(a.data());
    FAIL() << "expected the worker's exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("boom at step 4"), std::string::npos);
  }
  // the pool is still usable afterwards, and destruction does not hang
  EXPECT_NO_THROW(pool.step(a.data()));
}

TEST(ThreadPool, RunsEveryTaskOnceAndRethrows) {
  for (int threads : {1, 2, 3}) {
    ThreadPool tp(threads);
    std::vector<int> hits(37, 0);
    for (int rep = 0; rep < 50; ++rep) tp.run(37, [&](int t) { hits[t]++; });
    for (int h : hits) EXPECT_EQ(h, 50);
    EXPECT_THROW(tp.run(5, [](int t) { if (t == 3) throw std::logic_error("x"); }),
                 std::logic_error);
  }
  EXPECT_THROW(ThreadPool(0), std::invalid_argument);
}

}  // namespace
}  // namespace vild::envs
