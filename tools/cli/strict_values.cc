#include "tools/cli/strict_values.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "algorithms/il/factory.h"
#include "tools/cli/cli.h"

namespace vild::cli {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kMaxSteps = 1000000000000;  // 10^12 env or gradient steps
constexpr int64_t kMaxInt64 = INT64_MAX;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

}  // namespace

const std::vector<IntRange>& integer_ranges() {
  static const std::vector<IntRange> r = {
      {"--steps", 0, kMaxSteps},
      {"--seed", 0, kMaxInt64},
      {"--num-envs", 1, 4096},
      {"--threads", 1, 256},
      {"--torch-threads", 0, 256},
      {"--update-threads", 0, 256},
      {"--eval-every", 0, kMaxSteps},
      {"--eval-episodes", 1, 10000},
      {"--final-window", 1, 1000000},
      {"--checkpoint-every", 0, kMaxSteps},
      {"--replay-capacity", 1, 100000000},
      {"--trpo.batch-size", 1, 10000000},
      {"--trpo.cg-iters", 1, 10000},
      {"--trpo.value-epochs", 0, 10000},
      {"--trpo.value-minibatch", 1, 10000000},
      {"--ppo.batch-size", 1, 10000000},
      {"--ppo.epochs", 1, 10000},
      {"--sac.batch-size", 1, 1000000},
      {"--sac.random-steps", 0, kMaxSteps},
      {"--sac.update-after", 0, kMaxSteps},
      {"--il.batch-size", 1, 1000000},
      {"--il.d-step", 1, 10000},
      {"--vild.bc-steps", 0, 1000000000},
      {"--infogail.contexts", 0, 1000},
      {"--vail.z-dim", 1, 4096},
      {"--bc.batch-size", 1, 1000000},
      {"--bcd.bc-steps", 0, 1000000000},
  };
  return r;
}

std::string check_integer_text(const std::string& text, int64_t min, int64_t max) {
  const std::string s = trim(text);
  const std::string accepted = "accepted: " + std::to_string(min) + " to " + std::to_string(max);
  size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  bool digits = i < s.size();
  for (size_t j = i; j < s.size(); ++j) digits = digits && s[j] >= '0' && s[j] <= '9';
  if (!digits) return "'" + text + "' is not an integer; " + accepted;
  int64_t v = 0;
  const char* begin = s.data() + (s[0] == '+' ? 1 : 0);
  const auto res = std::from_chars(begin, s.data() + s.size(), v);
  if (res.ec == std::errc::result_out_of_range || v < min || v > max)
    return s + " is out of range; " + accepted;
  if (res.ec != std::errc() || res.ptr != s.data() + s.size())
    return "'" + text + "' is not an integer; " + accepted;
  return "";
}

namespace {
// the range checks registered with the option (CLI11 2.1 gives its ranges no name to look up)
void deactivate_validators(CLI::Option& opt) {
  for (int i = 0;; ++i) {
    try {
      opt.get_validator(i)->active(false);
    } catch (const CLI::OptionNotFound&) {
      return;
    }
  }
}
}  // namespace

void apply_strict_values(CLI::App& cmd) {
  for (const auto& r : integer_ranges()) {
    CLI::Option* opt = cmd.get_option_no_throw(r.option);
    if (!opt) continue;
    deactivate_validators(*opt);  // CLI11's POSITIVE / NONNEGATIVE ranges (a 300-digit bound)
    const int64_t lo = r.min, hi = r.max;
    opt->check(CLI::Validator([lo, hi](std::string& v) { return check_integer_text(v, lo, hi); },
                              "INT in " + std::to_string(lo) + ".." + std::to_string(hi),
                              "STRICT_INT"));
  }
  // real-valued options with a lower bound only: the bound in plain words
  for (const char* name : {"--checkpoint-interval-s"}) {
    CLI::Option* opt = cmd.get_option_no_throw(name);
    if (!opt) continue;
    deactivate_validators(*opt);
    opt->check(CLI::Validator(
        [](std::string& v) -> std::string {
          char* end = nullptr;
          const double x = std::strtod(v.c_str(), &end);
          if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || x < 0)
            return "'" + v + "' is not accepted; accepted: a number >= 0 (seconds)";
          return "";
        },
        "NUMBER >= 0", "STRICT_NONNEG"));
  }
}

// ---- option files ----

namespace {

bool valid_value(const std::string& v) {
  if (v.empty()) return false;
  if (v.front() == '"' || v.front() == '\'') return v.size() >= 2 && v.back() == v.front();
  if (v.front() == '[') return v.back() == ']';
  if (v == "true" || v == "false") return true;
  char* end = nullptr;
  std::strtod(v.c_str(), &end);
  return end != v.c_str() && *end == '\0';
}

bool valid_key(const std::string& k) {
  if (k.empty()) return false;
  for (char c : k)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      return false;
  return k.front() != '.' && k.back() != '.';
}

// key -> value of the file (after the syntax check), sections folded into dotted keys
std::map<std::string, std::string> read_option_file(const std::string& path, const CLI::App* cmd,
                                                    const std::string& flag,
                                                    std::map<std::string, int>* lines = nullptr) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw UsageError(flag + ": '" + path + "' does not exist (expected a TOML file of options)");
  if (!fs::is_regular_file(path, ec))
    throw UsageError(
        flag + ": '" + path + "' is not a regular file (expected a TOML file of options" +
        (fs::is_directory(path, ec) ? "; for a run directory use --resume DIR)" : ")"));
  std::ifstream in(path);
  if (!in.good()) throw UsageError(flag + ": cannot read '" + path + "': " + std::strerror(errno));
  std::map<std::string, std::string> out;
  std::string line, section;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#' || t[0] == ';') continue;
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (t[0] == '[') {
      const bool dbl = starts_with(t, "[[");
      const std::string close = dbl ? "]]" : "]";
      if (t.size() < close.size() * 2 + 1 ||
          t.compare(t.size() - close.size(), close.size(), close) != 0)
        throw UsageError(where + "malformed section header '" + t + "' (expected [name])");
      section = trim(t.substr(close.size(), t.size() - 2 * close.size()));
      if (!valid_key(section)) throw UsageError(where + "malformed section name '" + section + "'");
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string::npos)
      throw UsageError(where + "expected 'key = value', got '" + t + "'");
    std::string key = trim(t.substr(0, eq));
    if (key.size() >= 2 && key.front() == '"' && key.back() == '"')
      key = key.substr(1, key.size() - 2);
    std::string value = trim(t.substr(eq + 1));
    // a trailing comment after a complete value
    if (!value.empty() && value[0] != '"' && value[0] != '\'') {
      const auto hash = value.find('#');
      if (hash != std::string::npos) value = trim(value.substr(0, hash));
    }
    if (!valid_key(key)) throw UsageError(where + "malformed key '" + key + "'");
    const std::string full = section.empty() ? key : section + "." + key;
    if (!valid_value(value))
      throw UsageError(where + "key '" + full + "': malformed value '" + value +
                       "' (expected a quoted string, a number, true/false or [a, b])");
    if (cmd && !cmd->get_option_no_throw("--" + full))
      throw UsageError(where + "key '" + full + "' is not an option of `vild " + cmd->get_name() +
                       "` (see `vild " + cmd->get_name() + " --help`)");
    out[full] = value;
    if (lines) (*lines)[full] = n;
  }
  return out;
}

std::string unquote(std::string v) {
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front())
    return v.substr(1, v.size() - 2);
  return v;
}

// the same option value written two ways: "0.10" and "0.1", "100 100" and "[100, 100]"
bool same_value(const std::string& a, const std::string& b) {
  auto words = [](std::string v) {
    for (char& c : v)
      if (c == '[' || c == ']' || c == ',' || c == '"' || c == '\'') c = ' ';
    std::vector<std::string> w;
    std::istringstream in(v);
    for (std::string x; in >> x;) w.push_back(x);
    return w;
  };
  const auto wa = words(a), wb = words(b);
  if (wa.size() != wb.size()) return false;
  for (size_t i = 0; i < wa.size(); ++i) {
    auto boolean = [](const std::string& w) { return w == "false" ? "0" : w == "true" ? "1" : w; };
    if (boolean(wa[i]) == boolean(wb[i])) continue;
    char *ea = nullptr, *eb = nullptr;
    const double x = std::strtod(wa[i].c_str(), &ea), y = std::strtod(wb[i].c_str(), &eb);
    if (*ea != '\0' || *eb != '\0' || x != y) return false;
  }
  return true;
}

}  // namespace

void check_option_file(const std::string& path, const CLI::App* cmd, const std::string& flag) {
  (void)read_option_file(path, cmd, flag);
}

void check_train_command_line(const CLI::App& app, const std::vector<std::string>& args) {
  if (args.empty()) return;
  const std::string sub = args[0];
  if (sub != "train" && sub != "bc") return;
  const CLI::App* cmd = nullptr;
  try {
    cmd = app.get_subcommand(sub);
  } catch (const CLI::OptionNotFound&) {
    return;
  }
  std::string config, resume, algo, method;
  std::vector<std::string> given;  // option names as written, without the leading --
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (!starts_with(a, "--") || a == "--") continue;
    const auto eq = a.find('=');
    const std::string name = a.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    const bool inline_value = eq != std::string::npos;
    const std::string value =
        inline_value ? a.substr(eq + 1) : (i + 1 < args.size() ? args[i + 1] : "");
    if (name == "config") config = value;
    if (name == "resume") resume = value;
    if (name == "algo") algo = value;
    if (name == "method") method = value;
    given.push_back(name);
  }
  std::map<std::string, std::string> file;
  std::map<std::string, int> file_lines;
  if (!config.empty()) {
    file = read_option_file(config, cmd, "--config", &file_lines);
  } else if (!resume.empty() && fs::is_regular_file(resume + "/config.toml")) {
    file = read_option_file(resume + "/config.toml", nullptr, "--resume");
  }
  if (algo.empty() && file.count("algo")) algo = unquote(file["algo"]);
  if (method.empty() && file.count("method")) method = unquote(file["method"]);
  if (sub == "train") {
    if (algo.empty()) algo = "sac";
    if (method.empty()) method = "rl";
  }
  // prefixes that belong to one algo / method
  std::map<std::string, std::string> owner;  // prefix -> "--algo X" / "--method X"
  std::set<std::string> methods_with_demos;
  if (sub == "train") {
    for (const char* a : {"trpo", "ppo", "sac"}) owner[a] = "--algo " + std::string(a);
    for (const auto& m : algo::il_methods()) owner[m] = "--method " + m;
  } else {
    for (const char* m : {"coteaching", "bcd", "bcnd"}) owner[m] = "--method " + std::string(m);
  }
  // a --config file's keys count as given where the command line leaves them and their value
  // differs from the default (a run's config.toml lists every option, the others at their defaults)
  std::map<std::string, std::string> where;  // name -> "file:line: key 'name'" for file keys
  for (const auto& [key, value] :
       file_lines.empty() ? std::map<std::string, std::string>{} : file) {
    if (std::find(given.begin(), given.end(), key) != given.end()) continue;
    const CLI::Option* opt = cmd->get_option_no_throw("--" + key);
    if (!opt) continue;
    // an option without a default (a flag left unset is written "false")
    const std::string v = unquote(value), fallback = opt->get_default_str();
    if (fallback.empty() && (v.empty() || v == "false" || v == "0")) continue;
    if (same_value(v, fallback)) continue;
    given.push_back(key);
    where[key] = config + ":" + std::to_string(file_lines[key]) + ": key '" + key + "'";
  }
  const std::string chosen_algo = "--algo " + algo, chosen_method = "--method " + method;
  for (const auto& name : given) {
    std::string needs;
    const auto dot = name.find('.');
    if (dot != std::string::npos) {
      const auto it = owner.find(name.substr(0, dot));
      if (it != owner.end() && it->second != chosen_algo && it->second != chosen_method)
        needs = it->second;
    }
    if (sub == "train") {
      if (method == "rl" &&
          (name == "demos" || name == "demo-per-episode" || starts_with(name, "il.")))
        needs = "an imitation --method (" + join(algo::il_methods(), ", ") + ")";
      if (method != "vild" && (name == "is" || name == "reward")) needs = "--method vild";
    }
    if (!needs.empty())
      throw UsageError(
          (where.count(name) ? where[name] : "--" + name) + " applies to " + needs +
          " only, but this run uses " +
          (sub == "train" ? chosen_algo + " " + chosen_method : chosen_method) +
          (where.count(name) ? "; drop the key or change " : "; drop the option or change ") +
          (needs.rfind("--algo", 0) == 0 ? "--algo" : "--method"));
  }
}

}  // namespace vild::cli
