// registration of the Box2D environments (gym 0.10.5)
#include "envs/registry.h"

namespace vild::envs {

void register_box2d_envs() {}

}  // namespace vild::envs
