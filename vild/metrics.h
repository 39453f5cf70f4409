// vild/metrics.h: named scalars returned by updates (algorithms never log; the loop does)
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace vild {

/// e.g. {{"loss/policy", 0.12}, {"sac/alpha", 0.3}}
using Metrics = std::vector<std::pair<std::string, double>>;

}  // namespace vild
