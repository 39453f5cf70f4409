#include "algorithms/il/factory.h"

#include "envs/env.h"
#include "vild/demonstrations.h"
#include "vild/error.h"

namespace vild::algo {

std::vector<std::string> il_methods() { return {"vild"}; }

std::unique_ptr<RewardLearner> make_reward_learner(const std::string& method,
                                                   const IlConfigs& configs, const IlContext& ctx) {
  VILD_CHECK(ctx.demos && ctx.spec && ctx.trainer, "make_reward_learner: incomplete context");
  IlCommonConfig common = configs.common;
  common.seed = ctx.seed;
  if (method == "vild")
    return std::make_unique<Vild>(make_demo_tensors(*ctx.demos), configs.vild, common, ctx.algo,
                                  ctx.spec->id, ctx.max_steps);
  std::string known;
  for (const auto& m : il_methods()) known += (known.empty() ? "" : ", ") + m;
  throw Error("unknown imitation method '" + method + "'; expected one of: " + known);
}

}  // namespace vild::algo
