// vild/version.h: the project version (torch-free)
#pragma once

#include <string>

namespace vild {
/// the project version, e.g. "0.1.0"
std::string version();
}  // namespace vild
