#include "vild/collect.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <ATen/ATen.h>
#include <fmt/format.h>

#include "envs/box2d/heuristics.h"
#include "envs/env_pool.h"
#include "envs/rng.h"
#include "vild/demonstrations.h"
#include "vild/error.h"
#include "vild/rl_trainer.h"
#include "vild/run_dir.h"
#include "vild/seeding.h"
#include "vild/tensor_bridge.h"

namespace vild {

namespace {

class HeuristicExpert final : public ExpertPolicy {
 public:
  HeuristicExpert(const std::string& env_id, int n) : env_id_(env_id) {
    for (int i = 0; i < n; ++i) ctrls_.push_back(envs::make_heuristic(env_id));
  }
  std::string describe() const override { return "heuristic:" + env_id_; }
  void reset_env(int i) override { ctrls_[static_cast<size_t>(i)]->reset(); }
  void act(const float* obs, int n, int od, int ad, float* actions) override {
    for (int i = 0; i < n; ++i)
      ctrls_[static_cast<size_t>(i)]->act(obs + static_cast<size_t>(i) * od,
                                          actions + static_cast<size_t>(i) * ad);
  }
  bool supports_gains() const override { return env_id_ == "LunarLanderContinuous-v2"; }
  void set_gains(int i, double kp, double kd) override {
    auto* ll = dynamic_cast<envs::LunarLanderHeuristic*>(ctrls_[static_cast<size_t>(i)].get());
    VILD_CHECK(ll != nullptr, "set_gains: env ", env_id_, " has no PD gains to perturb");
    envs::LunarLanderGains g;
    g.angle_kp = kp;
    g.angle_kd = kd;
    ll->set_gains(g);
  }

 private:
  std::string env_id_;
  std::vector<std::unique_ptr<envs::HeuristicController>> ctrls_;
};

class TrainerExpert final : public ExpertPolicy {
 public:
  TrainerExpert(RlTrainer& t, bool det, std::string d)
      : trainer_(t), deterministic_(det), description_(std::move(d)) {}
  std::string describe() const override { return description_; }
  void seed(uint64_t s) override { trainer_.seed_sampler(s); }
  void act(const float* obs, int n, int od, int, float* actions) override {
    const at::Tensor a = trainer_.act(view_rows(obs, n, od), deterministic_).contiguous();
    std::memcpy(actions, a.data_ptr<float>(), sizeof(float) * static_cast<size_t>(a.numel()));
  }

 private:
  RlTrainer& trainer_;
  bool deterministic_;
  std::string description_;
};

// AR(1) / Ornstein-Uhlenbeck process x <- x + theta (mu - x) + sigma N(0, I), mu = 0
struct OuProcess {
  std::vector<double> x;
  void reset(int d) { x.assign(static_cast<size_t>(d), 0.0); }
  void step(envs::NumpyRandom& rng, double sigma, double theta = 0.15) {
    for (auto& v : x) v = v + theta * (0.0 - v) + sigma * rng.randn();
  }
};

}  // namespace

std::unique_ptr<ExpertPolicy> make_heuristic_expert(const std::string& env_id, int num_envs) {
  VILD_CHECK(envs::has_heuristic(env_id), "--expert heuristic: env '", env_id,
             "' has no heuristic controller (LunarLanderContinuous-v2 and BipedalWalker-v2 have "
             "one); give a checkpoint of a trained policy instead");
  return std::make_unique<HeuristicExpert>(env_id, num_envs);
}

std::unique_ptr<ExpertPolicy> make_trainer_expert(RlTrainer& trainer, bool deterministic,
                                                  std::string description) {
  return std::make_unique<TrainerExpert>(trainer, deterministic, std::move(description));
}

std::string demo_file_name(const std::string& env_id, int64_t pairs, const std::string& noise,
                           double level) {
  return fmt::format("{}_TRAJ-N{}_{}{:.2f}.h5", env_id, pairs, noise == "sdntn" ? "SDNTN" : noise,
                     level);
}

std::vector<CollectedLevel> collect_demonstrations(const CollectConfig& c, ExpertPolicy& expert) {
  VILD_CHECK(c.noise == "normal" || c.noise == "sdntn" || c.noise == "gains",
             "--noise must be normal, sdntn or gains, got '", c.noise, "'");
  VILD_CHECK(c.noise != "gains" || expert.supports_gains(),
             "--noise gains perturbs the PD gains of gym's LunarLander heuristic: use --env "
             "LunarLanderContinuous-v2 --expert heuristic");
  VILD_CHECK(!c.levels.empty(), "--levels is empty (e.g. --levels 0.01,0.05,0.1)");
  for (double l : c.levels) VILD_CHECK(l >= 0 && std::isfinite(l), "--levels: bad level ", l);
  VILD_CHECK(c.pairs >= 1, "--pairs must be >= 1, got ", c.pairs);
  VILD_CHECK(c.state_convention == kStateConventionSt || c.state_convention == kStateConventionSt1,
             "--state-convention must be ", kStateConventionSt, " or ", kStateConventionSt1,
             ", got '", c.state_convention, "'");
  const bool store_next = c.state_convention == kStateConventionSt1;
  VILD_CHECK(!c.out_dir.empty(), "--out is required");
  make_dirs(c.out_dir);

  envs::EnvPoolOptions po;
  po.num_envs = c.num_envs;
  po.num_threads = c.threads;
  po.seed = c.seed;
  envs::EnvPool pool(c.env_id, po);
  const auto& spec = pool.spec();
  const int n = pool.num_envs(), od = spec.obs_dim, ad = spec.act_dim;

  std::vector<CollectedLevel> out;
  for (double level : c.levels) {
    // same seed for every level: the same initial-state sequence
    pool.reset(true);
    expert.seed(derive_seed(c.seed, "expert"));
    std::vector<envs::NumpyRandom> noise_rng(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) noise_rng[i].seed_gym(derive_seed(c.seed + i, "demo-noise"));
    std::vector<OuProcess> ou(static_cast<size_t>(n)), ou2(static_cast<size_t>(n));
    std::vector<int> t(static_cast<size_t>(n), 0);
    auto start_episode = [&](int i) {
      expert.reset_env(i);
      ou[i].reset(c.noise == "gains" ? 1 : ad);
      ou2[i].reset(1);
      t[i] = 0;
    };
    for (int i = 0; i < n; ++i) start_episode(i);

    // per-env episode in progress; finished episodes are appended in completion order
    struct Episode {
      std::vector<float> states, actions, rewards;
    };
    std::vector<Episode> cur(static_cast<size_t>(n));
    DemoData data;
    data.obs_dim = od;
    data.act_dim = ad;
    int64_t episodes = 0;
    double return_sum = 0;
    std::vector<float> a(static_cast<size_t>(n) * ad), u(a.size()), exec(a.size());
    std::vector<float> obs(pool.batch().obs);
    while (data.rows() < c.pairs) {
      obs = pool.batch().obs;
      // gains noise: perturbed angle gains of the PD controller (reference 7.2), sigma decays
      // from the level to 0.001 over 500 steps, updated after each draw
      if (c.noise == "gains") {
        for (int i = 0; i < n; ++i) {
          const double sigma = level - (level - 0.001) * std::min(1.0, t[i] / 500.0);
          const double s_prev = t[i] == 0 ? level : sigma;
          ou[i].step(noise_rng[i], s_prev);
          ou2[i].step(noise_rng[i], s_prev);
          expert.set_gains(i, std::max(0.0, 0.5 - std::abs(ou[i].x[0])),
                           std::max(0.0, 1.0 - std::abs(ou2[i].x[0])));
        }
      }
      expert.act(obs.data(), n, od, ad, a.data());
      for (int i = 0; i < n; ++i) {
        float* ui = &u[static_cast<size_t>(i) * ad];
        const float* ai = &a[static_cast<size_t>(i) * ad];
        if (c.noise == "normal") {
          // u = a + N(0, sigma_k^2 I)
          for (int j = 0; j < ad; ++j) ui[j] = static_cast<float>(ai[j] + level * noise_rng[i].randn());
        } else if (c.noise == "sdntn") {
          // u = a + x_t |a|_1 / d_a, x_t = 0.85 x_{t-1} + sigma_t eps_t with sigma growing from
          // sigma_k to 2 sigma_k - 0.01 over 1000 steps (reference 7.1)
          const double sigma = t[i] == 0 ? level
                                         : level + (level - 0.01) * std::min(1.0, (t[i] - 1) / 1000.0);
          ou[i].step(noise_rng[i], sigma);
          double l1 = 0;
          for (int j = 0; j < ad; ++j) l1 += std::abs(ai[j]);
          for (int j = 0; j < ad; ++j) ui[j] = static_cast<float>(ai[j] + ou[i].x[j] * l1 / ad);
        } else {
          std::memcpy(ui, ai, sizeof(float) * ad);
        }
        // executed: clip(u, -1, 1) mapped to the env's bounds
        for (int j = 0; j < ad; ++j) {
          const float cl = std::clamp(ui[j], -1.f, 1.f);
          exec[static_cast<size_t>(i) * ad + j] =
              0.5f * (spec.act_high[j] + spec.act_low[j]) + 0.5f * (spec.act_high[j] - spec.act_low[j]) * cl;
        }
      }
      const auto& b = pool.step(exec.data());
      for (int i = 0; i < n; ++i) {
        Episode& e = cur[i];
        // s_t, or s_t+1: the state after the step (an episode's terminal state where it ended)
        const float* stored = &obs[static_cast<size_t>(i) * od];
        if (store_next)
          stored = b.done(i) ? &b.final_obs[static_cast<size_t>(i) * od]
                             : &b.obs[static_cast<size_t>(i) * od];
        e.states.insert(e.states.end(), stored, stored + od);
        e.actions.insert(e.actions.end(), &u[static_cast<size_t>(i) * ad], &u[static_cast<size_t>(i) * ad] + ad);
        e.rewards.push_back(b.reward[i]);
        ++t[i];
        if (b.done(i)) {
          if (data.rows() < c.pairs) {
            const size_t len = e.rewards.size();
            data.states.insert(data.states.end(), e.states.begin(), e.states.end());
            data.actions.insert(data.actions.end(), e.actions.begin(), e.actions.end());
            data.rewards.insert(data.rewards.end(), e.rewards.begin(), e.rewards.end());
            for (size_t r = 0; r < len; ++r) data.masks.push_back(r + 1 == len ? 0.f : 1.f);
            ++episodes;
            return_sum += b.episode_return[i];
          }
          e = Episode{};
          start_episode(i);
        }
      }
    }
    DemoProvenance prov;
    prov.env_id = c.env_id;
    prov.noise_model = c.noise == "sdntn" ? "SDNTN" : c.noise;
    prov.noise_level = level;
    prov.seed = static_cast<int64_t>(c.seed);
    prov.expert = expert.describe();
    prov.state_convention = c.state_convention;
    CollectedLevel lv;
    lv.level = level;
    lv.path = c.out_dir + "/" + demo_file_name(c.env_id, c.pairs, c.noise, level);
    write_demo_file(lv.path, data, prov);
    lv.rows = data.rows();
    lv.episodes = episodes;
    lv.mean_return = return_sum / static_cast<double>(std::max<int64_t>(1, episodes));
    if (c.progress)
      std::fprintf(stderr, "collect: %s level %.2f: %lld rows, %lld episodes, mean return %.1f\n",
                   c.env_id.c_str(), level, static_cast<long long>(lv.rows),
                   static_cast<long long>(lv.episodes), lv.mean_return);
    out.push_back(lv);
  }
  return out;
}

}  // namespace vild
