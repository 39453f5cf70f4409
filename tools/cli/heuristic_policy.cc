// the `heuristic` rollout policy: gym's hand-written controllers (Box2D envs), one per env
#include <vector>

#include "envs/box2d/heuristics.h"
#include "tools/cli/cli.h"
#include "tools/cli/rollout.h"

namespace vild::cli {

namespace {

class HeuristicPolicy final : public SimplePolicy {
 public:
  HeuristicPolicy(const envs::EnvSpec& spec, int n) : spec_(spec) {
    for (int i = 0; i < n; ++i) ctrls_.push_back(envs::make_heuristic(spec.id));
  }
  void reset_all() override {
    for (auto& c : ctrls_) c->reset();
  }
  void reset(int env) override { ctrls_[static_cast<size_t>(env)]->reset(); }
  void act(const float* obs, float* actions) override {
    for (size_t i = 0; i < ctrls_.size(); ++i)
      ctrls_[i]->act(obs + i * spec_.obs_dim, actions + i * spec_.act_dim);
  }

 private:
  envs::EnvSpec spec_;
  std::vector<std::unique_ptr<envs::HeuristicController>> ctrls_;
};

}  // namespace

std::unique_ptr<SimplePolicy> make_heuristic_policy(const envs::EnvSpec& spec, int num_envs) {
  if (!envs::has_heuristic(spec.id))
    throw UsageError("--policy heuristic: env '" + spec.id +
                     "' has no heuristic controller (LunarLanderContinuous-v2 and "
                     "BipedalWalker-v2 have one)");
  return std::make_unique<HeuristicPolicy>(spec, num_envs);
}

}  // namespace vild::cli
