// vild/logger.h: progress.csv and the live terminal line (torch-free).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace vild {

/// Appends rows to a CSV file with a fixed header. Each row is flushed, so a killed run loses
/// nothing it logged. Opening an existing file with the same header appends (resume). A header
/// that is the start of this one (a run written before columns were added at the end) is
/// rewritten with the new header and empty fields for the new columns, then appended to; any
/// other header throws.
class CsvLogger {
 public:
  CsvLogger(const std::string& path, std::vector<std::string> columns, bool append);
  ~CsvLogger();
  CsvLogger(const CsvLogger&) = delete;
  CsvLogger& operator=(const CsvLogger&) = delete;

  const std::vector<std::string>& columns() const { return columns_; }
  /// one value per column, in order (NaN is written as an empty field)
  void write(const std::vector<double>& values);
  /// keeps only the rows whose first column is <= max_step (used on resume)
  static void truncate_after(const std::string& path, double max_step);

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::FILE* file_ = nullptr;
};

/// a live status line: redrawn in place on a terminal, printed every `plain_every_s` seconds
/// otherwise (logs, CI)
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled = true, double plain_every_s = 30.0);
  void update(const std::string& text);
  void finish();

 private:
  bool enabled_, tty_;
  double plain_every_s_, last_plain_ = -1e9;
  size_t last_len_ = 0;
};

/// seconds since an arbitrary fixed point (steady clock)
double now_seconds();
/// "1h02m", "3m05s", "12s"
std::string format_duration(double seconds);

}  // namespace vild
