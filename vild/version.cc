#include "vild/version.h"

namespace vild {
std::string version() { return VILD_VERSION; }
}  // namespace vild
