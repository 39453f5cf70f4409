// registration of the MuJoCo environments (gym 0.10.5 `*-v2`)
#include "envs/mujoco/mujoco_envs.h"
#include "envs/registry.h"

namespace vild::envs {

void register_mujoco_envs() {
  register_env("HalfCheetah-v2", make_half_cheetah);
  register_env("Hopper-v2", make_hopper);
  register_env("Walker2d-v2", make_walker2d);
  register_env("Ant-v2", make_ant);
  register_env("Humanoid-v2", make_humanoid);
  register_env("Reacher-v2", make_reacher);
  register_env("Swimmer-v2", make_swimmer);
  register_env("InvertedPendulum-v2", make_inverted_pendulum);
}

}  // namespace vild::envs
