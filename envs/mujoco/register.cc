// registration of the MuJoCo environments (gym 0.10.5 `*-v2`)
#include "envs/mujoco/mujoco_envs.h"
#include "envs/registry.h"

namespace vild::envs {

void register_mujoco_envs() {
  register_env("HalfCheetah-v2", make_half_cheetah);
}

}  // namespace vild::envs
