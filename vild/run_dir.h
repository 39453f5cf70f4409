// vild/run_dir.h: the layout of a run directory and atomic file writes (torch-free).
//
//   <run>/config.toml      the resolved configuration (every option, defaults included)
//   <run>/progress.csv     one row per evaluation
//   <run>/summary.json     written at the end
//   <run>/checkpoints/     latest.pt (+ step-numbered copies when asked)
#pragma once

#include <string>

namespace vild {

struct RunDir {
  std::string root;
  std::string config() const { return root + "/config.toml"; }
  std::string progress_csv() const { return root + "/progress.csv"; }
  std::string summary_json() const { return root + "/summary.json"; }
  std::string checkpoints() const { return root + "/checkpoints"; }
  std::string latest_checkpoint() const { return checkpoints() + "/latest.pt"; }

  /// creates root and checkpoints/ (parents included); throws if root is a file
  void create() const;
  bool exists() const;
};

/// writes `content` to `path` atomically: a temp file in the same directory, fsync, rename
void atomic_write_file(const std::string& path, const std::string& content);
/// renames a finished temp file over `path` atomically (fsyncs it first)
void atomic_replace(const std::string& tmp_path, const std::string& path);
/// whole file as a string (throws naming the file)
std::string read_text_file(const std::string& path);
bool file_exists(const std::string& path);
void make_dirs(const std::string& path);

}  // namespace vild
