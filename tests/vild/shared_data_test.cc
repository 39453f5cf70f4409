// vild/shared_data.h: $VILD_SHARED_DIR overrides the folder CMake found when it configured the
// build (cmake/VildSharedDir.cmake, whose lookup order tests/cmake/find_shared_dir_test.cmake
// checks); the tests' VILD_SHARED_DIR is that same configured folder.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/scoped_env.h"
#include "vild/shared_data.h"

namespace {

namespace fs = std::filesystem;
using vild::test::ScopedEnv;

TEST(SharedData, TheConfiguredFolderIsTheTestsFolder) {
  ScopedEnv env("VILD_SHARED_DIR", std::nullopt);
  const std::string configured = VILD_SHARED_DIR;
  std::error_code ec;
  const std::string want = !configured.empty() && fs::is_directory(configured, ec) ? configured : "";
  EXPECT_EQ(vild::shared_data_dir(), want);
  EXPECT_EQ(vild::shared_data_path("reference_results"),
            want.empty() ? "" : (fs::path(want) / "reference_results").string());
}

TEST(SharedData, TheEnvironmentVariableOverridesIt) {
  {
    ScopedEnv env("VILD_SHARED_DIR", "/some/where/shared");
    EXPECT_EQ(vild::shared_data_dir(), "/some/where/shared");
    EXPECT_EQ(vild::shared_data_path("datasets/vild/TRAJ_h5"), "/some/where/shared/datasets/vild/TRAJ_h5");
  }
  ScopedEnv empty("VILD_SHARED_DIR", "");  // empty counts as unset
  const std::string configured = VILD_SHARED_DIR;
  std::error_code ec;
  EXPECT_EQ(vild::shared_data_dir(), !configured.empty() && fs::is_directory(configured, ec) ? configured : "");
}

}  // namespace
