// demonstration collection: noise models, whole episodes, files and attributes
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "envs/box2d/heuristics.h"
#include "vild/collect.h"
#include "vild/demonstrations.h"
#include "vild/error.h"

namespace vild {
namespace {

std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("vild_collect_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

// an expert whose action is a fixed value, so u - a is exactly the noise
class ConstantExpert final : public ExpertPolicy {
 public:
  explicit ConstantExpert(float v) : v_(v) {}
  std::string describe() const override { return "constant"; }
  void act(const float*, int n, int, int ad, float* actions) override {
    for (int i = 0; i < n * ad; ++i) actions[i] = v_;
  }

 private:
  float v_;
};

TEST(Collect, NormalNoiseVarianceMatchesLevel) {
  CollectConfig c;
  c.env_id = "HalfCheetah-v2";
  c.noise = "normal";
  c.levels = {0.05, 0.4, 1.0};
  c.pairs = 2000;
  c.num_envs = 2;
  c.out_dir = temp_dir("normal");
  ConstantExpert expert(0.2f);
  const auto levels = collect_demonstrations(c, expert);
  ASSERT_EQ(levels.size(), 3u);
  for (const auto& l : levels) {
    const DemoFile f = read_demo_file(l.path);
    EXPECT_GE(f.data.rows(), c.pairs);
    EXPECT_EQ(f.data.rows() % 1000, 0);  // whole 1000-step episodes
    EXPECT_EQ(f.data.masks.back(), 0.f);
    EXPECT_EQ(f.provenance.noise_model, "normal");
    EXPECT_DOUBLE_EQ(f.provenance.noise_level, l.level);
    EXPECT_EQ(f.provenance.env_id, "HalfCheetah-v2");
    EXPECT_EQ(f.provenance.state_convention, "s_t");
    double sum = 0, sq = 0;
    const double n = static_cast<double>(f.data.actions.size());
    for (float u : f.data.actions) {
      sum += u - 0.2;
      sq += (u - 0.2) * (u - 0.2);
    }
    const double mean = sum / n, var = sq / n - mean * mean;
    // the sample variance of n normal draws has relative sd sqrt(2/n) ~ 0.01 here
    EXPECT_NEAR(var / (l.level * l.level), 1.0, 0.05) << "level " << l.level;
    EXPECT_NEAR(mean, 0.0, 5 * l.level / std::sqrt(n));
    // stored unclipped: large levels exceed the bounds
    if (l.level >= 1.0) {
      float mx = 0;
      for (float u : f.data.actions) mx = std::max(mx, std::abs(u));
      EXPECT_GT(mx, 2.f);
    }
  }
}

TEST(Collect, SameSeedSameInitialStatesForEveryLevel) {
  CollectConfig c;
  c.env_id = "Pendulum-v0";
  c.levels = {0.0, 0.5};
  c.pairs = 400;
  c.out_dir = temp_dir("seed");
  ConstantExpert expert(0.f);
  const auto levels = collect_demonstrations(c, expert);
  const DemoFile a = read_demo_file(levels[0].path), b = read_demo_file(levels[1].path);
  ASSERT_EQ(a.data.rows(), 400);
  // the first state of every episode is the same across levels
  for (int64_t r : {int64_t{0}, int64_t{200}})
    for (int j = 0; j < 3; ++j) EXPECT_EQ(a.data.states[r * 3 + j], b.data.states[r * 3 + j]);
  EXPECT_NE(a.data.states[5 * 3], b.data.states[5 * 3]);  // then the noise changes the path
}

TEST(Collect, SdntnAndGainsRun) {
  CollectConfig c;
  c.env_id = "LunarLanderContinuous-v2";
  c.noise = "gains";
  c.levels = {0.01, 1.0};
  c.pairs = 300;
  c.out_dir = temp_dir("gains");
  auto heuristic = make_heuristic_expert(c.env_id, 1);
  const auto lv = collect_demonstrations(c, *heuristic);
  ASSERT_EQ(lv.size(), 2u);
  // low-noise gains keep the heuristic's quality (about 230); the file is within [-1, 1]
  EXPECT_GT(lv[0].mean_return, 100.0);
  const DemoFile f = read_demo_file(lv[0].path);
  for (float u : f.data.actions) EXPECT_LE(std::abs(u), 1.f);

  CollectConfig s = c;
  s.noise = "sdntn";
  s.out_dir = temp_dir("sdntn");
  const auto sv = collect_demonstrations(s, *heuristic);
  EXPECT_EQ(sv.size(), 2u);
  EXPECT_NE(read_demo_file(sv[0].path).provenance.noise_model.find("SDNTN"), std::string::npos);
}

// --state-convention s_t+1 pairs a_t with the state it led to, as the authors' LunarLander files
// do: the same episodes as the s_t file, each state one step later and each episode's last row
// its terminal state; with unperturbed gains a_t is the heuristic of the previous row's state
// (reference_spec 7.2's check of the authors' clean file)
TEST(Collect, NextStateConventionPairsEachActionWithTheStateItLedTo) {
  CollectConfig c;
  c.env_id = "LunarLanderContinuous-v2";
  c.noise = "gains";
  c.levels = {0.0};
  c.pairs = 600;
  c.out_dir = temp_dir("st");
  auto heuristic = make_heuristic_expert(c.env_id, 1);
  const DemoFile st = read_demo_file(collect_demonstrations(c, *heuristic)[0].path);
  CollectConfig n = c;
  n.state_convention = kStateConventionSt1;
  n.out_dir = temp_dir("st1");
  const DemoFile st1 = read_demo_file(collect_demonstrations(n, *heuristic)[0].path);
  EXPECT_EQ(st.provenance.state_convention, kStateConventionSt);
  EXPECT_EQ(st1.provenance.state_convention, kStateConventionSt1);
  ASSERT_EQ(st1.data.rows(), st.data.rows());
  EXPECT_EQ(st1.data.actions, st.data.actions);
  EXPECT_EQ(st1.data.masks, st.data.masks);
  const int od = st.data.obs_dim;
  int64_t checked = 0, ends = 0;
  double err_prev = 0, err_same = 0;  // |heuristic(stored state) - a_t|: previous row's, own row's
  for (int64_t t = 0; t < st.data.rows(); ++t) {
    const float* s1 = &st1.data.states[static_cast<size_t>(t * od)];
    const auto at = [&](int64_t row, int j) {
      return st1.data.actions[static_cast<size_t>(2 * row + j)];
    };
    if (st.data.masks[static_cast<size_t>(t)] != 0.f) {
      // within an episode: the next row's s_t, from which the heuristic chose a_t+1
      for (int j = 0; j < od; ++j)
        ASSERT_EQ(s1[j], st.data.states[static_cast<size_t>((t + 1) * od + j)]) << t;
      float a[2];
      envs::lunar_lander_heuristic(s1, a);
      err_prev += std::abs(a[0] - at(t + 1, 0)) + std::abs(a[1] - at(t + 1, 1));
      err_same += std::abs(a[0] - at(t, 0)) + std::abs(a[1] - at(t, 1));
      ++checked;
    } else {
      // an episode's end: its terminal state, not the next episode's first state
      ++ends;
      if (t + 1 < st.data.rows()) {
        bool same = true;
        for (int j = 0; j < od; ++j)
          same = same && s1[j] == st.data.states[static_cast<size_t>((t + 1) * od + j)];
        EXPECT_FALSE(same) << t;
      }
    }
  }
  ASSERT_GT(checked, 500);
  EXPECT_GE(ends, 2);
  // level 0's gains drift by at most 0.001 (the OU's floor), so the match is close, not exact;
  // the authors' clean file: 6e-4 against 0.12 per dimension
  EXPECT_LT(err_prev / (2.0 * checked), 2e-3);
  EXPECT_GT(err_same / (2.0 * checked), 0.02);
  n.state_convention = "s_t+2";
  EXPECT_THROW(collect_demonstrations(n, *heuristic), Error);
}

TEST(Collect, BadConfigFailsClearly) {
  CollectConfig c;
  c.env_id = "Pendulum-v0";
  c.out_dir = temp_dir("bad");
  ConstantExpert e(0.f);
  c.noise = "gains";
  EXPECT_THROW(collect_demonstrations(c, e), Error);  // gains need the LunarLander heuristic
  c.noise = "laplace";
  EXPECT_THROW(collect_demonstrations(c, e), Error);
  c.noise = "normal";
  c.levels = {};
  EXPECT_THROW(collect_demonstrations(c, e), Error);
  EXPECT_THROW(make_heuristic_expert("HalfCheetah-v2", 1), Error);
}

TEST(Collect, FileNameFollowsTheAuthors) {
  EXPECT_EQ(demo_file_name("Pendulum-v0", 1000, "normal", 0.1), "Pendulum-v0_TRAJ-N1000_normal0.10.h5");
  EXPECT_EQ(demo_file_name("HalfCheetah-v2", 1000, "sdntn", 1.0), "HalfCheetah-v2_TRAJ-N1000_SDNTN1.00.h5");
}

}  // namespace
}  // namespace vild
