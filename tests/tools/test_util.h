// tests/tools/test_util.h: running build/vild as a subprocess, and the file helpers the CLI tests
// share (fresh temporary directories, whole files, progress.csv rows)
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

/// an empty-to-be directory path $TMPDIR/vild_<prefix>_<name>_<pid> (removed if it exists)
inline std::string fresh_dir(const std::string& prefix, const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("vild_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

/// the whole file ("" if it cannot be read)
inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// writes `text` to `path`, creating its directory
inline void write_text(const std::string& path, const std::string& text) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  std::ofstream(path) << text;
}

/// a CSV file as rows of fields (the header included)
inline std::vector<std::vector<std::string>> csv_fields(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> r;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) r.push_back(f);
    rows.push_back(r);
  }
  return rows;
}

/// progress.csv's rows without the wall-clock columns (wall_s, steps_per_s, found by the header's
/// names: train and bc put steps_per_s in different columns), one string per row
inline std::vector<std::string> deterministic_rows(const std::string& path) {
  std::vector<std::string> rows;
  std::vector<bool> keep;
  for (const auto& fields : csv_fields(path)) {
    if (keep.empty())
      for (const auto& name : fields) keep.push_back(name != "wall_s" && name != "steps_per_s");
    std::string kept;
    for (size_t col = 0; col < fields.size(); ++col)
      if (col >= keep.size() || keep[col]) kept += fields[col] + ",";
    rows.push_back(kept);
  }
  return rows;
}

}  // namespace vild::test
