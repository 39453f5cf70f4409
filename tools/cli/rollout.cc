#include "tools/cli/rollout.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tools/cli/cli.h"
#include "vild/seeding.h"

namespace vild::cli {

ReturnStats RolloutResult::stats() const {
  ReturnStats s;
  if (returns.empty()) return s;
  const double n = static_cast<double>(returns.size());
  double sum = 0, sq = 0, len = 0;
  s.min = returns[0];
  s.max = returns[0];
  for (size_t i = 0; i < returns.size(); ++i) {
    sum += returns[i];
    len += lengths[i];
    s.min = std::min(s.min, returns[i]);
    s.max = std::max(s.max, returns[i]);
  }
  s.mean = sum / n;
  for (double r : returns) sq += (r - s.mean) * (r - s.mean);
  s.std = std::sqrt(sq / n);  // population std, as numpy's default
  s.mean_length = len / n;
  return s;
}

namespace {

class RandomPolicy final : public SimplePolicy {
 public:
  RandomPolicy(const envs::EnvSpec& spec, int n, uint64_t seed) : spec_(spec), rngs_(n) {
    for (int i = 0; i < n; ++i) rngs_[i].seed_gym(derive_seed(seed + i, "rollout-actions"));
  }
  void act(const float*, float* actions) override {
    const int ad = spec_.act_dim;
    for (size_t i = 0; i < rngs_.size(); ++i)
      for (int j = 0; j < ad; ++j)
        actions[i * ad + j] = static_cast<float>(rngs_[i].uniform(spec_.act_low[j], spec_.act_high[j]));
  }

 private:
  envs::EnvSpec spec_;
  std::vector<envs::NumpyRandom> rngs_;
};

class ZeroPolicy final : public SimplePolicy {
 public:
  ZeroPolicy(const envs::EnvSpec& spec, int n) : size_(static_cast<size_t>(n) * spec.act_dim) {}
  void act(const float*, float* actions) override { std::fill(actions, actions + size_, 0.f); }

 private:
  size_t size_;
};

}  // namespace

std::unique_ptr<SimplePolicy> make_heuristic_policy(const envs::EnvSpec& spec, int num_envs);

std::unique_ptr<SimplePolicy> make_simple_policy(const std::string& name, const envs::EnvSpec& spec,
                                                 int num_envs, uint64_t seed) {
  if (name == "random") return std::make_unique<RandomPolicy>(spec, num_envs, seed);
  if (name == "zero") return std::make_unique<ZeroPolicy>(spec, num_envs);
  if (name == "heuristic") return make_heuristic_policy(spec, num_envs);
  throw UsageError("--policy: unknown policy '" + name + "'; accepted: random, zero, heuristic");
}

}  // namespace vild::cli
