// tools/experiment/run_files.h: reading a run directory (the run contract: config.toml,
// progress.csv, summary.json, checkpoints/latest.pt). A run is finished iff summary.json exists;
// interrupted iff checkpoints/latest.pt exists without summary.json.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "vild/json_io.h"

namespace vild::experiment {

/// a numeric CSV file (progress.csv): empty or non-numeric fields read as NaN
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  /// index of a column, -1 if absent
  int col(const std::string& name) const;
  /// a whole column (NaN-filled if absent)
  std::vector<double> column(const std::string& name) const;
  /// the columns whose name starts with `prefix` followed by digits, ordered by that number
  std::vector<std::string> numbered_columns(const std::string& prefix) const;
};
/// reads a CSV file; an absent file gives an empty Csv
Csv read_csv(const std::string& path);
/// the same from a stream (the first line is the header; rows of another width are skipped)
Csv parse_csv(std::istream& in);

enum class RunState { kNew, kInterrupted, kFinished };
RunState run_state(const std::string& run_dir);
const char* to_string(RunState s);

/// rows of progress.csv behind last_progress()'s recent rate (100k steps at the MuJoCo specs'
/// evaluation every 5000: one row is too noisy a clock, it holds one evaluation or none)
constexpr int kRecentRows = 20;
/// the latest logged step and wall time of a run (from the last row of progress.csv); false if
/// none. `recent_rate` (optional): seconds per step over the last kRecentRows rows (from row 1 on:
/// rows 0 and 1 may be all warm-up, random actions), once there are at least 3 rows (NaN before)
/// - the current speed, which the first rows do not show
bool last_progress(const std::string& run_dir, double* step, double* wall_s, double* recent_rate = nullptr);

/// the JSON in `path`, or null when it is missing or unreadable (a file being written)
Json read_json_or_null(const std::string& path);

}  // namespace vild::experiment
