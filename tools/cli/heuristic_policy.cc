// the `heuristic` rollout policy: gym's hand-written controllers (Box2D envs), one per env, the
// same experts `vild collect --expert heuristic` uses
#include "envs/box2d/heuristics.h"
#include "tools/cli/cli.h"
#include "tools/cli/rollout.h"
#include "vild/collect.h"

namespace vild::cli {

namespace {

class HeuristicPolicy final : public SimplePolicy {
 public:
  HeuristicPolicy(const envs::EnvSpec& spec, int n)
      : spec_(spec), n_(n), expert_(make_heuristic_expert(spec.id, n)) {}
  void reset_all() override {
    for (int i = 0; i < n_; ++i) expert_->reset_env(i);
  }
  void reset(int env) override { expert_->reset_env(env); }
  void act(const float* obs, float* actions) override {
    expert_->act(obs, n_, spec_.obs_dim, spec_.act_dim, actions);
  }

 private:
  envs::EnvSpec spec_;
  int n_;
  std::unique_ptr<ExpertPolicy> expert_;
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
