// envs/mujoco/mujoco_envs.h: factories of the MuJoCo environments (one .cc per env).
#pragma once

#include <memory>

#include "envs/mujoco/mujoco_env.h"

namespace vild::envs {

std::unique_ptr<Env> make_half_cheetah(const EnvOptions& opts);

}  // namespace vild::envs
