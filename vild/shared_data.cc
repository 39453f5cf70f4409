#include "vild/shared_data.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#ifndef VILD_CONFIGURED_SHARED_DIR
#define VILD_CONFIGURED_SHARED_DIR ""
#endif

namespace vild {

std::string shared_data_dir() {
  if (const char* e = std::getenv("VILD_SHARED_DIR"); e != nullptr && *e != '\0') return e;
  const std::string configured = VILD_CONFIGURED_SHARED_DIR;
  std::error_code ec;
  if (!configured.empty() && std::filesystem::is_directory(configured, ec)) return configured;
  return "";
}

std::string shared_data_path(const std::string& sub) {
  const std::string dir = shared_data_dir();
  return dir.empty() ? "" : (std::filesystem::path(dir) / sub).string();
}

}  // namespace vild
