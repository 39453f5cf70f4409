// registration of the Box2D environments (gym 0.10.5)
#include "envs/box2d/bipedal_walker.h"
#include "envs/box2d/lunar_lander.h"
#include "envs/registry.h"

namespace vild::envs {

void register_box2d_envs() {
  register_env("LunarLanderContinuous-v2", make_lunar_lander_continuous);
  register_env("BipedalWalker-v2", make_bipedal_walker);
}

}  // namespace vild::envs
