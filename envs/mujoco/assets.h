// envs/mujoco/assets.h: the MJCF model files compiled into the library.
#pragma once

#include <map>
#include <string>

namespace vild::envs {

/// model name (file name without .xml, e.g. "half_cheetah") -> MJCF text
const std::map<std::string, std::string>& embedded_mjcf();

}  // namespace vild::envs
