#include "tools/experiment/run_files.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <limits>
#include <sstream>

#include "vild/run_dir.h"

namespace vild::experiment {

namespace {

std::vector<std::string> split_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

double parse_field(const std::string& s) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str()) return std::numeric_limits<double>::quiet_NaN();
  return v;
}

}  // namespace

int Csv::col(const std::string& name) const {
  auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

std::vector<double> Csv::column(const std::string& name) const {
  const int c = col(name);
  std::vector<double> out(rows.size(), std::numeric_limits<double>::quiet_NaN());
  if (c < 0) return out;
  for (size_t i = 0; i < rows.size(); ++i)
    if (static_cast<size_t>(c) < rows[i].size()) out[i] = rows[i][c];
  return out;
}

std::vector<std::string> Csv::numbered_columns(const std::string& prefix) const {
  std::vector<std::pair<long, std::string>> found;
  for (const auto& h : header) {
    if (h.size() <= prefix.size() || h.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = h.substr(prefix.size());
    if (!std::all_of(rest.begin(), rest.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
      continue;
    found.emplace_back(std::stol(rest), h);
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(f.second);
  return out;
}

Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Csv{};
  return parse_csv(in);
}

Csv parse_csv(std::istream& in) {
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = split_line(line);
  while (std::getline(in, line)) {
    if (line.empty() || line == "\r") continue;
    const auto fields = split_line(line);
    if (fields.size() != csv.header.size()) continue;  // a row cut by a kill mid-write
    std::vector<double> row;
    row.reserve(fields.size());
    for (const auto& f : fields) row.push_back(parse_field(f));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

RunState run_state(const std::string& run_dir) {
  RunDir rd{run_dir};
  if (file_exists(rd.summary_json())) return RunState::kFinished;
  if (file_exists(rd.latest_checkpoint())) return RunState::kInterrupted;
  return RunState::kNew;
}

const char* to_string(RunState s) {
  switch (s) {
    case RunState::kNew: return "new";
    case RunState::kInterrupted: return "interrupted";
    case RunState::kFinished: return "finished";
  }
  return "?";
}

bool last_progress(const std::string& run_dir, double* step, double* wall_s, double* recent_rate) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (recent_rate) *recent_rate = nan;
  std::ifstream in(RunDir{run_dir}.progress_csv());
  if (!in) return false;
  std::string header, line;
  if (!std::getline(in, header)) return false;
  const auto h = split_line(header);
  const auto si = std::find(h.begin(), h.end(), "step") - h.begin();
  const auto wi = std::find(h.begin(), h.end(), "wall_s") - h.begin();
  if (si >= static_cast<long>(h.size())) return false;
  const bool has_wall = wi < static_cast<long>(h.size());
  // (step, wall_s) of the last kRecentRows + 1 rows, and how many rows there are
  std::deque<std::pair<double, double>> tail;
  int rows = 0;
  while (std::getline(in, line)) {
    const auto f = split_line(line);
    if (f.size() != h.size()) continue;
    tail.emplace_back(parse_field(f[si]), has_wall ? parse_field(f[wi]) : nan);
    if (static_cast<int>(tail.size()) > kRecentRows + 1) tail.pop_front();
    ++rows;
  }
  if (tail.empty()) return false;
  *step = tail.back().first;
  *wall_s = tail.back().second;
  if (recent_rate && has_wall && rows >= 3) {
    // rows 0 and 1 may be all warm-up (random actions): the window starts at row 1 at the earliest
    const size_t first = rows - 1 <= kRecentRows ? static_cast<size_t>(tail.size() - (rows - 1)) : 0;
    const double ds = *step - tail[first].first, dw = *wall_s - tail[first].second;
    if (ds > 0 && dw >= 0) *recent_rate = dw / ds;
  }
  return std::isfinite(*step);
}

Json read_json_or_null(const std::string& path) {
  try {
    if (file_exists(path)) return read_json_file(path);
  } catch (const std::exception&) {
  }
  return Json();
}

}  // namespace vild::experiment
