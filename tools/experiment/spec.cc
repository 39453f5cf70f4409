#include "tools/experiment/spec.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "vild/error.h"
#include "vild/run_dir.h"
#include "vild/share_dir.h"
#include "vild/shared_data.h"

namespace fs = std::filesystem;

namespace vild::experiment {

namespace {

void check_keys(const Json& j, const std::string& where, const std::set<std::string>& accepted) {
  VILD_CHECK(j.is_object(), where, ": expected a JSON object, got ", dump_json(j));
  for (const auto& [k, v] : j.items()) {
    if (accepted.count(k)) continue;
    std::string list;
    for (const auto& a : accepted) list += (list.empty() ? "" : ", ") + a;
    throw Error(where + ": unknown key '" + k + "'; accepted keys: " + list);
  }
}

std::string get_string(const Json& j, const std::string& key, const std::string& where,
                       const std::string& fallback = {}, bool required = false) {
  if (!j.contains(key)) {
    VILD_CHECK(!required, where, ": the key '", key, "' is required");
    return fallback;
  }
  VILD_CHECK(j.at(key).is_string(), where, ".", key, ": expected a string, got ", dump_json(j.at(key)));
  return j.at(key).get<std::string>();
}

std::vector<std::string> get_strings(const Json& j, const std::string& key, const std::string& where) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  VILD_CHECK(j.at(key).is_array(), where, ".", key, ": expected a list of strings, got ", dump_json(j.at(key)));
  for (const auto& x : j.at(key)) {
    if (x.is_number_integer()) {  // numbers are accepted as arguments ("--steps", 3000)
      out.push_back(x.dump());
      continue;
    }
    if (x.is_number()) {
      const double v = x.get<double>();
      out.push_back(v == std::floor(v) && std::fabs(v) < 1e15 ? std::to_string(static_cast<int64_t>(v))
                                                              : fmt::format("{}", v));
      continue;
    }
    VILD_CHECK(x.is_string(), where, ".", key, ": expected strings, got ", dump_json(x));
    out.push_back(x.get<std::string>());
  }
  return out;
}

std::vector<double> get_numbers(const Json& j, const std::string& key, const std::string& where) {
  std::vector<double> out;
  if (!j.contains(key)) return out;
  VILD_CHECK(j.at(key).is_array(), where, ".", key, ": expected a list of numbers, got ", dump_json(j.at(key)));
  for (const auto& x : j.at(key)) {
    VILD_CHECK(x.is_number(), where, ".", key, ": expected numbers, got ", dump_json(x));
    out.push_back(x.get<double>());
  }
  return out;
}

int64_t get_int(const Json& j, const std::string& key, const std::string& where, int64_t fallback) {
  if (!j.contains(key)) return fallback;
  VILD_CHECK(j.at(key).is_number() && j.at(key).get<double>() >= 0 &&
                 j.at(key).get<double>() == std::floor(j.at(key).get<double>()),
             where, ".", key, ": expected a non-negative integer, got ", dump_json(j.at(key)));
  return j.at(key).get<int64_t>();
}

void check_id(const std::string& id, const std::string& where) {
  VILD_CHECK(!id.empty() && std::all_of(id.begin(), id.end(),
                                        [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; }),
             where, ": id '", id, "' must be non-empty and use only letters, digits, '_', '-', '.'",
             " (it names a directory)");
}

std::string default_data_dir() {
  if (const char* e = std::getenv("VILD_DATA"); e && *e) return e;
  return shared_data_path("datasets/vild/TRAJ_h5");  // vild/shared_data.h; "" when not found
}

}  // namespace

std::string arg_value(const std::vector<std::string>& args, const std::string& flag) {
  std::string v;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == flag && i + 1 < args.size())
      v = args[i + 1];
    else if (args[i].rfind(flag + "=", 0) == 0)
      v = args[i].substr(flag.size() + 1);
  }
  return v;
}

std::string format_level(double level) { return fmt::format("{:.2f}", level); }

std::string substitute(const std::string& s, const std::map<std::string, std::string>& vars) {
  std::string out;
  for (size_t i = 0; i < s.size();) {
    if (s.compare(i, 2, "${") == 0) {
      const size_t end = s.find('}', i);
      VILD_CHECK(end != std::string::npos, "unterminated ${ in '", s, "'");
      const std::string name = s.substr(i + 2, end - i - 2);
      auto it = vars.find(name);
      if (it == vars.end()) {
        std::string known;
        for (const auto& [k, v] : vars) known += (known.empty() ? "" : ", ") + k;
        throw Error("unknown variable ${" + name + "} in '" + s + "'; known here: " + known);
      }
      out += it->second;
      i = end + 1;
    } else {
      out += s[i++];
    }
  }
  return out;
}

const TaskSpec& ExperimentSpec::task(const std::string& id) const {
  for (const auto& t : tasks)
    if (t.id == id) return t;
  throw Error("experiment '" + name + "': no task '" + id + "'");
}

const MethodSpec& ExperimentSpec::method(const std::string& id) const {
  for (const auto& m : methods)
    if (m.id == id) return m;
  throw Error("experiment '" + name + "': no method '" + id + "'");
}

ExperimentSpec parse_spec(const Json& j, const SpecContext& ctx) {
  check_keys(j, "spec", {"name", "description", "figure", "seeds", "steps", "final_window",
                         "levels", "common_args", "tasks", "methods", "figures"});
  ExperimentSpec s;
  s.raw = j;
  s.name = get_string(j, "name", "spec", "", true);
  check_id(s.name, "spec.name");
  s.description = get_string(j, "description", "spec");
  s.figure = get_string(j, "figure", "spec");
  for (double x : get_numbers(j, "seeds", "spec")) {
    VILD_CHECK(x >= 0 && x == std::floor(x), "spec.seeds: expected non-negative integers, got ", x);
    s.seeds.push_back(static_cast<uint64_t>(x));
  }
  VILD_CHECK(!s.seeds.empty(), "spec.seeds: at least one seed is required, e.g. [1, 2, 3, 4, 5]");
  s.steps = get_int(j, "steps", "spec", 0);
  s.final_window = static_cast<int>(get_int(j, "final_window", "spec", 100));
  VILD_CHECK(s.final_window > 0, "spec.final_window: must be > 0");
  const auto levels = get_numbers(j, "levels", "spec");
  if (j.contains("common_args")) {
    VILD_CHECK(j.at("common_args").is_object(), "spec.common_args: expected {\"train\": [...], \"bc\": [...]}");
    for (const auto& [cmd, v] : j.at("common_args").items())
      s.common_args[cmd] = get_strings(j.at("common_args"), cmd, "spec.common_args");
  }
  s.figures = get_strings(j, "figures", "spec");
  for (const auto& f : s.figures)
    VILD_CHECK(f == "curves" || f == "covariance" || f == "contexts", "spec.figures: unknown figure '",
               f, "'; accepted: curves, covariance, contexts");
  const std::string data = ctx.data_dir.empty() ? default_data_dir() : ctx.data_dir;

  VILD_CHECK(j.contains("tasks") && j.at("tasks").is_array() && !j.at("tasks").empty(),
             "spec.tasks: a non-empty list of tasks is required");
  for (const auto& tj : j.at("tasks")) {
    const std::string where = "spec.tasks[" + std::to_string(s.tasks.size()) + "]";
    check_keys(tj, where, {"id", "name", "env", "noise", "levels", "demos", "cov_true", "args", "steps"});
    TaskSpec t;
    t.id = get_string(tj, "id", where, "", true);
    check_id(t.id, where + ".id");
    t.name = get_string(tj, "name", where, t.id);
    t.env = get_string(tj, "env", where, "", true);
    t.noise = get_string(tj, "noise", where, "none");
    t.levels = tj.contains("levels") ? get_numbers(tj, "levels", where) : levels;
    t.args = get_strings(tj, "args", where);
    t.steps = get_int(tj, "steps", where, 0);
    std::map<std::string, std::string> vars = {{"data", data}, {"out", ctx.out_dir},
                                               {"spec_dir", ctx.spec_dir}, {"env", t.env},
                                               {"noise", t.noise}, {"task", t.id}};
    if (tj.contains("demos")) {
      const Json& d = tj.at("demos");
      if (d.is_array()) {
        for (const auto& f : get_strings(tj, "demos", where)) t.demos.push_back(substitute(f, vars));
      } else {
        check_keys(d, where + ".demos", {"dir", "pattern"});
        const std::string dir = substitute(get_string(d, "dir", where + ".demos", "", true), vars);
        const std::string pattern = get_string(d, "pattern", where + ".demos", "", true);
        VILD_CHECK(pattern.find("${level}") != std::string::npos, where,
                   ".demos.pattern: must contain ${level} (one file per noise level), got '", pattern, "'");
        VILD_CHECK(!t.levels.empty(), where, ".demos: a pattern needs the noise levels (\"levels\")");
        for (double lv : t.levels) {
          auto v2 = vars;
          v2["level"] = format_level(lv);
          t.demos.push_back(dir + "/" + substitute(pattern, v2));
        }
      }
    }
    t.cov_true = get_numbers(tj, "cov_true", where);
    if (t.cov_true.empty() && t.noise == "normal")  // Gaussian noise of std sigma_k: C_k = sigma_k^2
      for (double lv : t.levels) t.cov_true.push_back(lv * lv);
    for (const auto& o : s.tasks) VILD_CHECK(o.id != t.id, where, ": duplicate task id '", t.id, "'");
    s.tasks.push_back(std::move(t));
  }

  VILD_CHECK(j.contains("methods") && j.at("methods").is_array() && !j.at("methods").empty(),
             "spec.methods: a non-empty list of methods is required");
  for (const auto& mj : j.at("methods")) {
    const std::string where = "spec.methods[" + std::to_string(s.methods.size()) + "]";
    check_keys(mj, where, {"id", "name", "command", "args", "steps"});
    MethodSpec m;
    m.id = get_string(mj, "id", where, "", true);
    check_id(m.id, where + ".id");
    m.name = get_string(mj, "name", where, m.id);
    m.command = get_string(mj, "command", where, "train");
    VILD_CHECK(m.command == "train" || m.command == "bc", where, ".command: expected train or bc, got '",
               m.command, "'");
    m.args = get_strings(mj, "args", where);
    m.steps = get_int(mj, "steps", where, 0);
    for (const auto& o : s.methods) VILD_CHECK(o.id != m.id, where, ": duplicate method id '", m.id, "'");
    s.methods.push_back(std::move(m));
  }
  return s;
}

ExperimentSpec load_spec(const std::string& path, SpecContext ctx, std::string* resolved_path) {
  std::string p = path;
  // a name is looked up unless a spec file of that name is here: a folder named like the spec
  // (e.g. an experiment directory `--out ant` made by an earlier run) does not shadow it
  if (!fs::is_regular_file(p) && p.find('/') == std::string::npos) {
    std::vector<std::string> candidates = {"tools/experiments/" + p + ".json", "tools/experiments/" + p};
    std::error_code ec;
    const auto exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {  // build/vild -> <repo>/tools/experiments
      candidates.push_back((exe.parent_path() / ".." / "tools" / "experiments" / (p + ".json")).string());
    }
    // the installed copy (<prefix>/share/vild/tools/experiments) or $VILD_SHARE_DIR (vild/share_dir.h)
    if (const std::string shared = share_dir(); !shared.empty())
      candidates.push_back(shared + "/tools/experiments/" + p + ".json");
#ifdef VILD_SPEC_DIR
    candidates.push_back(std::string(VILD_SPEC_DIR) + "/" + p + ".json");  // the source tree built from
#endif
    std::string tried;
    for (const auto& c : candidates) {
      if (fs::is_regular_file(c)) {
        p = c;
        break;
      }
      tried += (tried.empty() ? "" : ", ") + c;
    }
    VILD_CHECK(fs::is_regular_file(p), "experiment spec '", path, "' not found (tried ", tried,
               "; give a path, or a name of a file in tools/experiments/ such as 'tiny')");
  }
  VILD_CHECK(!fs::is_directory(p), "experiment spec '", path, "' is a folder, expected a spec file "
             "(.json); give the file's path, or a name of a file in tools/experiments/ such as 'tiny'");
  VILD_CHECK(fs::exists(p), "experiment spec '", path, "' not found (give a path, or a name of a file in "
             "tools/experiments/ such as 'tiny')");
  if (ctx.spec_dir.empty()) ctx.spec_dir = fs::weakly_canonical(fs::path(p)).parent_path().string();
  if (resolved_path) *resolved_path = p;
  try {
    return parse_spec(read_json_file(p), ctx);
  } catch (const Error& e) {
    throw Error(p + ": " + e.what());
  }
}

std::vector<RunSpec> expand_runs(const ExperimentSpec& spec, const std::string& out_dir) {
  std::vector<RunSpec> runs;
  for (uint64_t seed : spec.seeds) {
    for (const auto& t : spec.tasks) {
      for (const auto& m : spec.methods) {
        RunSpec r;
        r.task = t.id;
        r.method = m.id;
        r.seed = seed;
        r.id = t.id + "/" + m.id + "/seed" + std::to_string(seed);
        r.dir = out_dir + "/runs/" + r.id;
        r.steps = m.steps > 0 ? m.steps : (t.steps > 0 ? t.steps : spec.steps);
        VILD_CHECK(r.steps > 0, "experiment '", spec.name, "': no steps for ", r.id,
                   " (set \"steps\" in the spec, the task or the method)");
        const std::map<std::string, std::string> vars = {
            {"env", t.env}, {"seed", std::to_string(seed)}, {"steps", std::to_string(r.steps)},
            {"task", t.id}, {"method", m.id}, {"run", r.dir}, {"out", out_dir}, {"noise", t.noise}};
        std::vector<std::string> tail;
        auto add = [&](const std::vector<std::string>& args) {
          for (const auto& a : args) {
            if (a == "${demos}") {
              VILD_CHECK(!t.demos.empty(), "experiment '", spec.name, "': method '", m.id,
                         "' uses ${demos} but task '", t.id, "' has no \"demos\"");
              tail.insert(tail.end(), t.demos.begin(), t.demos.end());
            } else {
              tail.push_back(substitute(a, vars));
            }
          }
        };
        auto it = spec.common_args.find(m.command);
        if (it != spec.common_args.end()) add(it->second);
        add(t.args);
        add(m.args);
        const std::vector<std::string> head = {m.command, "--env", t.env, "--steps", std::to_string(r.steps),
                                               "--seed", std::to_string(seed)};
        r.start_args = head;
        r.start_args.insert(r.start_args.end(), {"--out", r.dir});
        r.start_args.insert(r.start_args.end(), tail.begin(), tail.end());
        r.resume_args = head;
        r.resume_args.insert(r.resume_args.end(), {"--resume", r.dir});
        r.resume_args.insert(r.resume_args.end(), tail.begin(), tail.end());
        runs.push_back(std::move(r));
      }
    }
  }
  return runs;
}

}  // namespace vild::experiment
