#include "vild/demonstrations.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

#include "envs/env.h"
#include "vild/error.h"
#include "vild/hdf5_file.h"
#include "vild/hdf5_probe.h"
#include "vild/version.h"

namespace vild {
namespace {

namespace fs = std::filesystem;

constexpr const char* kStatesKey = "expert_states";
constexpr const char* kActionsKey = "expert_actions";
constexpr const char* kMasksKey = "expert_masks";
constexpr const char* kRewardsKey = "expert_rewards";
constexpr const char* kSourcePathKey = "expert_source_path";
using hdf5::kRecreateHint;

// ---------------------------------------------------------------------------------------------
// validation and conversion

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// converts a [n] or [n, 1] array ([n, cols] / [n] for 2-D fields) to float with range checks
std::vector<float> to_float(const hdf5::NumericArray& a, const std::string& path, const char* key) {
  std::vector<float> out(a.values.size());
  for (size_t i = 0; i < a.values.size(); ++i) {
    double v = a.values[i];
    if (std::isfinite(v) && std::fabs(v) > FLT_MAX) {
      throw Error(detail::concat(path, ": ", key, " entry ", i, " is ", format_number(v),
                                 ", outside the float32 range; expected finite float32 values"));
    }
    out[i] = static_cast<float>(v);
  }
  return out;
}

// number of columns of a per-row matrix field: [n, c] -> c, [n] -> 1
int64_t matrix_columns(const hdf5::NumericArray& a, const std::string& path, const char* key,
                       const char* dim_name) {
  if (a.dims.size() == 2) return static_cast<int64_t>(a.dims[1]);
  if (a.dims.size() == 1) return 1;
  throw Error(detail::concat(path, ": ", key, " has shape ", hdf5::shape_string(a.dims),
                             ", expected [n, ", dim_name, "] (one row per step)"));
}

void check_vector_shape(const hdf5::NumericArray& a, const std::string& path, const char* key) {
  bool ok = a.dims.size() == 1 || (a.dims.size() == 2 && a.dims[1] == 1);
  if (!ok) {
    throw Error(detail::concat(path, ": ", key, " has shape ", hdf5::shape_string(a.dims),
                               ", expected [n] (one value per row)"));
  }
}

void validate_impl(const DemoData& d, const std::string& path, int obs_dim, int act_dim,
                   const std::string& expected_from) {
  VILD_CHECK(d.obs_dim > 0 && d.act_dim > 0, path, ": obs_dim ", d.obs_dim, " and act_dim ",
             d.act_dim, " must be >= 1 (", kStatesKey, " / ", kActionsKey, " have no columns)");
  const int64_t n = d.rows();
  VILD_CHECK(n > 0, path, ": ", kMasksKey, " has 0 rows, expected at least one whole episode");
  auto check_rows = [&](size_t size, int64_t cols, const char* key) {
    VILD_CHECK(static_cast<int64_t>(size) == n * cols, path, ": ", key, " has ", size,
               " entries, expected ", n, " rows x ", cols, " = ", n * cols,
               " (every key needs one entry per row of ", kMasksKey, ")");
  };
  check_rows(d.states.size(), d.obs_dim, kStatesKey);
  check_rows(d.actions.size(), d.act_dim, kActionsKey);
  check_rows(d.rewards.size(), 1, kRewardsKey);
  const std::string from = expected_from.empty() ? "" : " of " + expected_from;
  VILD_CHECK(obs_dim <= 0 || d.obs_dim == obs_dim, path, ": ", kStatesKey, " has ", d.obs_dim,
             " columns but obs_dim", from, " is ", obs_dim,
             "; use demonstrations recorded for this env");
  VILD_CHECK(act_dim <= 0 || d.act_dim == act_dim, path, ": ", kActionsKey, " has ", d.act_dim,
             " columns but act_dim", from, " is ", act_dim,
             "; use demonstrations recorded for this env");
  auto check_finite = [&](const std::vector<float>& v, int64_t cols, const char* key) {
    for (size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        throw Error(detail::concat(path, ": ", key, "[", static_cast<int64_t>(i) / cols, ", ",
                                   static_cast<int64_t>(i) % cols, "] is ", format_number(v[i]),
                                   ", expected finite values; the file is corrupt or was "
                                   "recorded from a diverged rollout, drop or regenerate it"));
      }
    }
  };
  check_finite(d.states, d.obs_dim, kStatesKey);
  check_finite(d.actions, d.act_dim, kActionsKey);
  check_finite(d.rewards, 1, kRewardsKey);
  for (int64_t i = 0; i < n; ++i) {
    float m = d.masks[static_cast<size_t>(i)];
    VILD_CHECK(m == 0.0f || m == 1.0f, path, ": ", kMasksKey, "[", i, "] is ", format_number(m),
               ", expected 0 or 1 (mask = 1 - done, 0 at the last row of each episode); regenerate "
               "the file");
  }
  VILD_CHECK(d.masks.back() == 0.0f, path, ": ", kMasksKey, " is 1 at the last row (", n - 1,
             "), expected 0: the file must end with a whole episode; cut it after the last "
             "row whose mask is 0");
}

std::string infer_state_convention(const std::string& env_id) {
  return env_id.rfind("LunarLander", 0) == 0 ? kStateConventionSt1 : kStateConventionSt;
}

hdf5::NumericArray read_field(const hdf5::ReadFile& file, const char* key) {
  if (!file.has(key)) {
    throw Error(detail::concat(file.path(), ": missing dataset '", key, "' (keys found: ",
                               file.keys(), "); a demonstration file needs ", kStatesKey, ", ",
                               kActionsKey, ", ", kMasksKey, " and ", kRewardsKey));
  }
  return file.read_numeric(key);
}

}  // namespace

// -----------------------------------------------------------------------------------------------
// reading and writing one file

void validate_demo_data(const DemoData& data, const std::string& path, int obs_dim, int act_dim,
                        const std::string& env_id) {
  validate_impl(data, path, obs_dim, act_dim, env_id.empty() ? "" : "env '" + env_id + "'");
}

static DemoFile read_demo_file_in_process(const std::string& path);

DemoFile read_demo_file(const std::string& path) {
  // a corrupt file that crashes or hangs libhdf5 does so in a child, and becomes an error here
  hdf5::survive_in_child(path, [&] { (void)read_demo_file_in_process(path); });
  return read_demo_file_in_process(path);
}

static DemoFile read_demo_file_in_process(const std::string& path) {
  std::error_code ec;
  VILD_CHECK(fs::exists(path, ec), path,
             ": no such demonstration file; check the path (expected an HDF5 .h5 file)");
  VILD_CHECK(!fs::is_directory(path, ec), path,
             ": is a directory, expected an HDF5 file (pass it to Demonstrations::load)");
  if (::access(path.c_str(), R_OK) != 0 && (errno == EACCES || errno == EPERM))  // not "not HDF5"
    throw Error(path + ": permission denied (" + std::strerror(errno) +
                "); make the file readable (chmod a+r)");
  VILD_CHECK(hdf5::is_hdf5_file(path), path,
             ": not an HDF5 file (no HDF5 signature: empty, truncated or another format); ",
             kRecreateHint);
  const hdf5::ReadFile file(path);

  DemoFile out;
  out.path = path;
  hdf5::NumericArray states = read_field(file, kStatesKey);
  hdf5::NumericArray actions = read_field(file, kActionsKey);
  hdf5::NumericArray masks = read_field(file, kMasksKey);
  hdf5::NumericArray rewards = read_field(file, kRewardsKey);

  DemoData& d = out.data;
  d.obs_dim = static_cast<int>(matrix_columns(states, path, kStatesKey, "obs_dim"));
  d.act_dim = static_cast<int>(matrix_columns(actions, path, kActionsKey, "act_dim"));
  check_vector_shape(masks, path, kMasksKey);
  check_vector_shape(rewards, path, kRewardsKey);
  const uint64_t n = states.dims.empty() ? 0 : states.dims[0];
  auto check_n = [&](const hdf5::NumericArray& a, const char* key) {
    VILD_CHECK(a.dims[0] == n, path, ": ", key, " has ", a.dims[0], " rows but ", kStatesKey,
               " has ", n, "; every key needs one entry per row");
  };
  check_n(actions, kActionsKey);
  check_n(masks, kMasksKey);
  check_n(rewards, kRewardsKey);
  d.states = to_float(states, path, kStatesKey);
  d.actions = to_float(actions, path, kActionsKey);
  d.rewards = to_float(rewards, path, kRewardsKey);
  d.masks.resize(masks.values.size());
  for (size_t i = 0; i < masks.values.size(); ++i) {
    double m = masks.values[i];
    VILD_CHECK(m == 0.0 || m == 1.0, path, ": ", kMasksKey, "[", i, "] is ", format_number(m),
               ", expected 0 or 1 (mask = 1 - done, 0 at the last row of each episode); regenerate "
               "the file");
    d.masks[i] = static_cast<float>(m);
  }

  // the authors' string (ignored by the method, kept as metadata)
  if (file.has(kSourcePathKey)) file.read_string(kSourcePathKey, &out.expert_source_path);

  // provenance attributes on the root group
  DemoProvenance& p = out.provenance;
  bool any = false;
  any |= file.attr_string("env_id", &p.env_id);
  any |= file.attr_string("noise_model", &p.noise_model);
  any |= file.attr_double("noise_level", &p.noise_level);
  any |= file.attr_int64("seed", &p.seed);
  any |= file.attr_string("expert", &p.expert);
  any |= file.attr_string("vild_version", &p.vild_version);
  any |= file.attr_string("state_convention", &p.state_convention);
  out.has_vild_attributes = any;
  VILD_CHECK(p.state_convention.empty() || p.state_convention == kStateConventionSt ||
                 p.state_convention == kStateConventionSt1,
             path, ": attribute state_convention is '", p.state_convention, "', expected '",
             kStateConventionSt, "' or '", kStateConventionSt1, "'");

  // complete from the authors' file name pattern, then the folder name (<env>-v<N>)
  DemoFileName parsed;
  if (parse_demo_file_name(path, &parsed)) {
    if (p.env_id.empty()) p.env_id = parsed.env_id;
    if (p.noise_model.empty()) p.noise_model = parsed.noise_model;
    if (std::isnan(p.noise_level)) p.noise_level = parsed.noise_level;
    out.size_tag = parsed.size_tag;
    out.deterministic = parsed.deterministic;
  }
  if (p.env_id.empty()) p.env_id = env_id_from_folder(path);
  // authors' files have no state_convention: infer it from the env (LunarLander: s_t+1)
  if (p.state_convention.empty() && !p.env_id.empty()) {
    p.state_convention = infer_state_convention(p.env_id);
  }

  validate_demo_data(d, path);
  return out;
}

void write_demo_file(const std::string& path, const DemoData& data, DemoProvenance provenance) {
  validate_demo_data(data, path);
  provenance.vild_version = version();
  if (provenance.state_convention.empty()) provenance.state_convention = kStateConventionSt;
  VILD_CHECK(provenance.state_convention == kStateConventionSt ||
                 provenance.state_convention == kStateConventionSt1,
             path, ": state_convention is '", provenance.state_convention, "', expected '",
             kStateConventionSt, "' or '", kStateConventionSt1, "'");
  const std::string tmp = path + ".tmp";
  try {
    hdf5::WriteFile file(tmp);
    const auto n = static_cast<uint64_t>(data.rows());
    std::vector<int32_t> masks(data.masks.begin(), data.masks.end());
    file.write_f32(kStatesKey, {n, static_cast<uint64_t>(data.obs_dim)}, data.states.data());
    file.write_f32(kActionsKey, {n, static_cast<uint64_t>(data.act_dim)}, data.actions.data());
    file.write_i32(kMasksKey, {n}, masks.data());
    file.write_f32(kRewardsKey, {n}, data.rewards.data());
    file.attr_string("env_id", provenance.env_id);
    file.attr_string("noise_model", provenance.noise_model);
    file.attr_f64("noise_level", provenance.noise_level);
    file.attr_i64("seed", provenance.seed);
    file.attr_string("expert", provenance.expert);
    file.attr_string("vild_version", provenance.vild_version);
    file.attr_string("state_convention", provenance.state_convention);
    file.close();
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(detail::concat(path, ": cannot move ", tmp, " into place (", ec.message(), ")"));
  }
}

// -----------------------------------------------------------------------------------------------
// Demonstrations

Demonstrations Demonstrations::load(const std::vector<std::string>& inputs,
                                    const DemoLoadOptions& options) {
  VILD_CHECK(!inputs.empty(),
             "no demonstration inputs given; pass .h5 files, directories or glob patterns");
  const std::vector<std::string> paths = expand_demo_inputs(inputs);
  // as read_demo_file, with one child for all files
  hdf5::survive_in_child(paths,
                         [](const std::string& path) { (void)read_demo_file_in_process(path); });
  std::vector<DemoFile> files;
  for (const std::string& path : paths) files.push_back(read_demo_file_in_process(path));
  return from_files(std::move(files), options);
}

Demonstrations Demonstrations::load(const std::vector<std::string>& inputs,
                                    const envs::EnvSpec& spec, DemoLoadOptions options) {
  options.obs_dim = spec.obs_dim;
  options.act_dim = spec.act_dim;
  options.env_id = spec.id;
  return load(inputs, options);
}

Demonstrations Demonstrations::from_files(std::vector<DemoFile> files,
                                          const DemoLoadOptions& options) {
  VILD_CHECK(!files.empty(), "no demonstration files given; pass at least one .h5 file");
  if (options.sort_by_level) {
    std::stable_sort(files.begin(), files.end(), [](const DemoFile& a, const DemoFile& b) {
      double la = a.provenance.noise_level, lb = b.provenance.noise_level;
      bool na = std::isnan(la), nb = std::isnan(lb);
      if (na != nb) return nb;  // known levels first
      if (!na && la != lb) return la < lb;
      std::string ba = fs::path(a.path).filename().string(),
                  bb = fs::path(b.path).filename().string();
      if (ba != bb) return ba < bb;
      return a.path < b.path;
    });
  }

  Demonstrations out;
  out.obs_dim_ = options.obs_dim > 0 ? options.obs_dim : files.front().data.obs_dim;
  out.act_dim_ = options.act_dim > 0 ? options.act_dim : files.front().data.act_dim;
  const std::string dims_from =
      options.obs_dim > 0 || options.act_dim > 0
          ? (options.env_id.empty() ? std::string("the env") : "env '" + options.env_id + "'")
          : "the first file '" + files.front().path + "'";
  std::string env_from;  // which file set env_id_
  out.env_id_ = options.env_id;
  std::string convention_from;
  out.state_convention_.clear();

  for (const DemoFile& f : files) {
    validate_impl(f.data, f.path, out.obs_dim_, out.act_dim_, dims_from);
    const std::string& fenv = f.provenance.env_id;
    if (!fenv.empty()) {
      if (!options.env_id.empty()) {
        VILD_CHECK(!options.check_env_id || fenv == options.env_id, f.path,
                   ": the file is for env '", fenv, "' but the env is '", options.env_id,
                   "'; load demonstrations made for ", options.env_id,
                   " (or set check_env_id = false)");
      } else if (out.env_id_.empty()) {
        out.env_id_ = fenv;
        env_from = f.path;
      } else {
        VILD_CHECK(fenv == out.env_id_, f.path, ": the file is for env '", fenv, "' but ", env_from,
                   " is for '", out.env_id_,
                   "'; all demonstrations of one run must come from the same env");
      }
    }
    std::string conv = f.provenance.state_convention;
    if (conv.empty()) conv = infer_state_convention(options.env_id);
    if (out.state_convention_.empty()) {
      out.state_convention_ = conv;
      convention_from = f.path;
    } else {
      VILD_CHECK(conv == out.state_convention_, f.path, ": state convention '", conv, "' but ",
                 convention_from, " has '", out.state_convention_,
                 "'; files storing s_t and s_t+1 cannot be mixed, load them separately");
    }
  }

  int64_t total = 0;
  for (const DemoFile& f : files) total += f.data.rows();
  out.states_.reserve(static_cast<size_t>(total * out.obs_dim_));
  out.actions_.reserve(static_cast<size_t>(total * out.act_dim_));
  out.masks_.reserve(static_cast<size_t>(total));
  out.rewards_.reserve(static_cast<size_t>(total));
  out.ids_.reserve(static_cast<size_t>(total));

  for (size_t fi = 0; fi < files.size(); ++fi) {
    DemoFile& f = files[fi];
    const int64_t base = out.rows();
    const int64_t n = f.data.rows();
    DemoProvenance prov = f.provenance;
    if (prov.state_convention.empty()) prov.state_convention = out.state_convention_;
    auto add_demonstrator = [&](int64_t begin, int64_t end, int64_t episode_index) {
      Demonstrator dem;
      dem.path = f.path;
      dem.provenance = prov;
      dem.file_index = static_cast<int64_t>(fi);
      dem.episode_index = episode_index;
      dem.row_begin = base + begin;
      dem.row_end = base + end;
      for (int64_t r = begin; r < end; ++r) dem.episodes += f.data.masks[r] == 0.0f ? 1 : 0;
      const auto k = static_cast<int64_t>(out.demonstrators_.size());
      out.ids_.insert(out.ids_.end(), static_cast<size_t>(end - begin), k);
      out.demonstrators_.push_back(std::move(dem));
    };
    if (options.one_id_per_episode) {
      int64_t begin = 0, episode = 0;
      for (int64_t r = 0; r < n; ++r) {
        if (f.data.masks[r] == 0.0f) {
          add_demonstrator(begin, r + 1, episode++);
          begin = r + 1;
        }
      }
    } else {
      add_demonstrator(0, n, -1);
    }
    out.states_.insert(out.states_.end(), f.data.states.begin(), f.data.states.end());
    out.actions_.insert(out.actions_.end(), f.data.actions.begin(), f.data.actions.end());
    out.masks_.insert(out.masks_.end(), f.data.masks.begin(), f.data.masks.end());
    out.rewards_.insert(out.rewards_.end(), f.data.rewards.begin(), f.data.rewards.end());
    f.data = DemoData();  // release the file's copy early
  }
  return out;
}

int64_t Demonstrations::num_episodes() const {
  int64_t n = 0;
  for (const auto& d : demonstrators_) n += d.episodes;
  return n;
}

const float* Demonstrations::next_state(int64_t row) const {
  VILD_CHECK(row >= 0 && row < rows(), "next_state: row ", row, " out of range [0, ", rows(), ")");
  VILD_CHECK(has_next_state(row), "next_state: row ", row,
             " ends an episode (mask 0), its next state was not recorded; check "
             "has_next_state(row) first");
  return state(row + 1);
}

std::vector<float> Demonstrations::next_states() const {
  std::vector<float> out(states_.size());
  const auto d = static_cast<size_t>(obs_dim_);
  for (int64_t r = 0; r < rows(); ++r) {
    const float* src = has_next_state(r) ? state(r + 1) : state(r);
    std::copy(src, src + d, out.begin() + static_cast<std::ptrdiff_t>(r * obs_dim_));
  }
  return out;
}

std::vector<float> Demonstrations::next_state_valid() const {
  std::vector<float> out(masks_.size());
  for (size_t r = 0; r < masks_.size(); ++r) out[r] = masks_[r] != 0.0f ? 1.0f : 0.0f;
  return out;
}

const Demonstrator& Demonstrations::demonstrator(int64_t k) const {
  VILD_CHECK(k >= 0 && k < num_demonstrators(), "demonstrator id ", k, " out of range [0, ",
             num_demonstrators(), ")");
  return demonstrators_[static_cast<size_t>(k)];
}

std::vector<int64_t> Demonstrations::row_indices(int64_t k) const {
  const Demonstrator& d = demonstrator(k);
  std::vector<int64_t> out(static_cast<size_t>(d.rows()));
  for (int64_t i = 0; i < d.rows(); ++i) out[static_cast<size_t>(i)] = d.row_begin + i;
  return out;
}

std::vector<std::vector<int64_t>> Demonstrations::row_index_lists() const {
  std::vector<std::vector<int64_t>> out;
  out.reserve(demonstrators_.size());
  for (int64_t k = 0; k < num_demonstrators(); ++k) out.push_back(row_indices(k));
  return out;
}

DemoData Demonstrations::demonstrator_data(int64_t k) const {
  const Demonstrator& dem = demonstrator(k);
  DemoData d;
  d.obs_dim = obs_dim_;
  d.act_dim = act_dim_;
  auto b = static_cast<std::ptrdiff_t>(dem.row_begin), e = static_cast<std::ptrdiff_t>(dem.row_end);
  d.states.assign(states_.begin() + b * obs_dim_, states_.begin() + e * obs_dim_);
  d.actions.assign(actions_.begin() + b * act_dim_, actions_.begin() + e * act_dim_);
  d.masks.assign(masks_.begin() + b, masks_.begin() + e);
  d.rewards.assign(rewards_.begin() + b, rewards_.begin() + e);
  return d;
}

}  // namespace vild
