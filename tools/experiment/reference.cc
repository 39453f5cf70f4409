#include "tools/experiment/reference.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <regex>
#include <sstream>

#include "tools/experiment/run_files.h"
#include "tools/experiment/spec.h"
#include "vild/error.h"
#include "vild/shared_data.h"
#include "vild/stats.h"

namespace fs = std::filesystem;

namespace vild::experiment {

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// the whole decompressed text of a .gz file
std::string read_gz(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  VILD_CHECK(f != nullptr, "reference curve '", path, "': cannot open it");
  std::string text;
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(f, buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
  int err = Z_OK;
  const char* msg = gzerror(f, &err);
  const std::string why = err == Z_OK || err == Z_STREAM_END ? "" : std::string(msg ? msg : "?");
  gzclose(f);
  VILD_CHECK(n == 0 && why.empty(), "reference curve '", path, "': not a readable gzip file (",
             why.empty() ? "read error" : why,
             "); re-copy it from the reference results, or report with --no-reference");
  return text;
}

}  // namespace

bool reference_key(const std::vector<std::string>& run_args, ReferenceKey* key) {
  if (run_args.empty()) return false;
  const std::string command = run_args[0];
  const std::string method = arg_value(run_args, "--method");
  *key = ReferenceKey{};
  if (command == "bc") {
    // reference_spec 6: BC, Co-teaching (COBC) and BC-D (DBC)
    static const std::map<std::string, std::string> kBc = {
        {"bc", "BC"}, {"coteaching", "COBC"}, {"bcd", "DBC"}};
    const auto it = kBc.find(method.empty() ? "bc" : method);
    if (it == kBc.end()) return false;
    key->folders = {it->second};
    return true;
  }
  if (command != "train") return false;
  const std::string algo =
      upper(arg_value(run_args, "--algo").empty() ? "trpo" : arg_value(run_args, "--algo"));
  static const std::map<std::string, std::string> kIl = {
      {"vild", "VILD"}, {"gail", "GAIL"}, {"airl", "AIRL"},
      {"meirl", "IRL"}, {"vail", "VAIL"}, {"infogail", "INFOGAIL"}};
  const auto it = kIl.find(method);
  if (it == kIl.end()) return false;
  const std::string base = it->second + "_" + algo;
  // the authors' Pendulum and LunarLander VILD runs are the BCE-reward variant (VILD_*_BCE), their
  // Humanoid InfoGAIL the linear one
  key->folders = {base, base + "_BCE", base + "_LINEAR"};
  if (method == "vild") {
    const std::string is = arg_value(run_args, "--is");
    key->must_contain = is == "none" ? "_alp0.00_" : "_alp2.00_";  // default: truncated IS
  }
  return true;
}

bool reference_dataset_suffix(const std::string& noise, std::string* suffix) {
  const std::string n = lower(noise);
  if (n == "normal" || n.empty())
    *suffix = "";
  else if (n == "sdntn")
    *suffix = "_SDNTN";
  else if (n == "heuristic")
    *suffix = "_heuristic";
  else
    return false;
  return true;
}

ReferenceCell load_reference(const std::string& dir, const std::string& env,
                             const std::string& noise, const ReferenceKey& key, int window) {
  ReferenceCell cell;
  cell.mean = cell.se = std::numeric_limits<double>::quiet_NaN();
  std::string suffix;
  if (dir.empty() || !reference_dataset_suffix(noise, &suffix)) return cell;
  for (const auto& folder : key.folders) {
    const fs::path d = fs::path(dir) / folder / env;
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    // <env>-traj_type7_N<pairs><suffix>-<folder>-<hyper-parameters>_s<seed>.csv.gz
    std::string env_re;
    for (char c : env)
      env_re +=
          std::isalnum(static_cast<unsigned char>(c)) ? std::string(1, c) : std::string("\\") + c;
    const std::regex name(env_re + "-traj_type7_N[0-9]+" + suffix + "-" + folder +
                          "-.*_s([0-9]+)\\.csv\\.gz");
    std::map<uint64_t, std::string> by_seed;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string f = e.path().filename().string();
      std::smatch m;
      if (!std::regex_match(f, m, name)) continue;
      if (!key.must_contain.empty() && f.find(key.must_contain) == std::string::npos) continue;
      by_seed[std::stoull(m[1].str())] = e.path().string();
    }
    if (by_seed.empty()) continue;
    cell.where = folder + "/" + env + "/" + env + "-traj_type7_N*" + suffix + "-" + folder + "-*" +
                 (key.must_contain.empty() ? "" : key.must_contain + "*") + "_s*.csv.gz";
    std::vector<double> scores;
    for (const auto& [seed, file] : by_seed) {
      std::istringstream text(read_gz(file));
      const Csv csv = parse_csv(text);
      VILD_CHECK(csv.col("step") >= 0 && csv.col("r_avg") >= 0, "reference curve '", file,
                 "': no step and r_avg columns (has: ", csv.header.size(), " columns)");
      ReferenceRun r;
      r.seed = seed;
      r.file = file;
      r.steps = csv.column("step");
      r.returns = csv.column("r_avg");
      std::vector<double> finite;
      for (double v : r.returns)
        if (std::isfinite(v)) finite.push_back(v);
      if (finite.empty()) continue;
      r.score = mean_of_last(finite, static_cast<size_t>(window));
      for (const auto& column : csv.numbered_columns("cov_k"))
        r.final_cov.push_back(csv.rows.back()[static_cast<size_t>(csv.col(column))]);
      scores.push_back(r.score);
      cell.runs.push_back(std::move(r));
    }
    cell.mean = mean(scores);
    cell.se = standard_error(scores, 0);
    return cell;
  }
  return cell;
}

std::string default_reference_dir() {
  if (const char* e = std::getenv("VILD_REFERENCE"); e && *e) return e;
  const std::string dir = shared_data_path("reference_results");  // vild/shared_data.h
  std::error_code ec;
  return !dir.empty() && fs::is_directory(dir, ec) ? dir : "";
}

}  // namespace vild::experiment
