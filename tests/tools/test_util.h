// tests/tools/test_util.h: running build/vild as a subprocess
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace vild::test {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

/// runs a shell command and captures its standard output
inline CommandResult run_shell(const std::string& cmd) {
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// runs `build/vild <args>` and captures its output (stdout and stderr together)
inline CommandResult run_vild(const std::string& args) {
  return run_shell(std::string(VILD_BUILD_DIR) + "/vild " + args + " 2>&1");
}

}  // namespace vild::test
