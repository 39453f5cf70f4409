// vild/shared_data.h: where the authors' shared data is (datasets/vild/TRAJ_h5,
// reference_results, docs/env_dims.tsv), the default of `vild experiment`'s data and reference
// folders (torch-free).
#pragma once

#include <string>

namespace vild {

/// $VILD_SHARED_DIR when set and non-empty; else the folder CMake found at configure time
/// (cmake/VildSharedDir.cmake: $VILD_SHARED_DIR, ../shared beside the source tree, or ../shared
/// beside a local git origin) when it is still a directory; else "".
std::string shared_data_dir();

/// shared_data_dir() / sub, or "" when shared_data_dir() is ""
std::string shared_data_path(const std::string& sub);

}  // namespace vild
