// tests/vild/demo_test_util.h: what the demonstration tests share (demonstrations_test.cc,
// demo_paths_test.cc, demo_summary_test.cc, hdf5_file_test.cc): a temp directory per test, small
// data sets, an authors'-style file writer (raw HDF5 C API, so tests can write what vild refuses
// to) and an error-message matcher.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "vild/demonstrations.h"
#include "vild/error.h"

namespace vild::demo_test {

namespace fs = std::filesystem;

// a fresh directory per test under the gtest temp dir
class DemoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("vild_demos_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// a small data set: episodes of the given lengths, values that identify row and column
inline DemoData make_data(const std::vector<int>& episode_lengths, int obs_dim = 3, int act_dim = 2,
                          float offset = 0.0f) {
  DemoData d;
  d.obs_dim = obs_dim;
  d.act_dim = act_dim;
  int row = 0;
  for (int len : episode_lengths) {
    for (int t = 0; t < len; ++t, ++row) {
      for (int j = 0; j < obs_dim; ++j) d.states.push_back(offset + row + 0.01f * j);
      for (int j = 0; j < act_dim; ++j) d.actions.push_back(-1.5f + 0.1f * row + 0.5f * j);
      d.masks.push_back(t + 1 == len ? 0.0f : 1.0f);
      d.rewards.push_back(0.5f * row - 1.0f);
    }
  }
  return d;
}

// writes an authors'-style file with the raw C API (float64 arrays, int32 masks, no attributes),
// so that the tests can also write what write_demo_file refuses to write
struct RawFile {
  std::vector<double> states;
  std::vector<hsize_t> states_dims;
  std::vector<double> actions;
  std::vector<hsize_t> actions_dims;
  std::vector<int> masks;
  std::vector<double> rewards;
  std::string skip_key;
  std::string source_path = "TRAJ_crowd/some_expert.p";
  bool vlen_source_path = false;  // a variable-length string in the global heap, as in the
                                  // authors' files, instead of h5py's fixed-length bytes
};

inline RawFile raw_from(const DemoData& d) {
  RawFile r;
  r.states.assign(d.states.begin(), d.states.end());
  r.states_dims = {static_cast<hsize_t>(d.rows()), static_cast<hsize_t>(d.obs_dim)};
  r.actions.assign(d.actions.begin(), d.actions.end());
  r.actions_dims = {static_cast<hsize_t>(d.rows()), static_cast<hsize_t>(d.act_dim)};
  r.masks.assign(d.masks.begin(), d.masks.end());
  r.rewards.assign(d.rewards.begin(), d.rewards.end());
  return r;
}

inline void write_raw(const std::string& path, const RawFile& r) {
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  auto put = [&](const char* key, const std::vector<hsize_t>& dims, hid_t type, const void* data) {
    if (r.skip_key == key) return;
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t ds = H5Dcreate2(file, key, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(H5Dwrite(ds, type == H5T_STD_I32LE ? H5T_NATIVE_INT : H5T_NATIVE_DOUBLE, H5S_ALL,
                       H5S_ALL, H5P_DEFAULT, data),
              0);
    H5Dclose(ds);
    H5Sclose(space);
  };
  put("expert_states", r.states_dims, H5T_IEEE_F64LE, r.states.data());
  put("expert_actions", r.actions_dims, H5T_IEEE_F64LE, r.actions.data());
  put("expert_masks", {static_cast<hsize_t>(r.masks.size())}, H5T_STD_I32LE, r.masks.data());
  put("expert_rewards", {static_cast<hsize_t>(r.rewards.size())}, H5T_IEEE_F64LE, r.rewards.data());
  // h5py-style fixed-length bytes scalar, or a variable-length string
  hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, r.vlen_source_path ? H5T_VARIABLE : r.source_path.size());
  H5Tset_strpad(str, H5T_STR_NULLPAD);
  hid_t scalar = H5Screate(H5S_SCALAR);
  hid_t ds =
      H5Dcreate2(file, "expert_source_path", str, scalar, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = r.source_path.c_str();
  if (r.vlen_source_path)
    H5Dwrite(ds, str, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text);
  else
    H5Dwrite(ds, str, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.source_path.data());
  H5Dclose(ds);
  H5Sclose(scalar);
  H5Tclose(str);
  H5Fclose(file);
}

inline DemoProvenance make_provenance(double level) {
  DemoProvenance p;
  p.env_id = "Toy-v0";
  p.noise_model = "normal";
  p.noise_level = level;
  p.seed = 9007199254740993LL;  // 2^53 + 1: not representable as a double
  p.expert = "experts/toy_sac.pt";
  return p;
}

// runs stmt, expects a vild::Error whose one-line message contains every part
template <typename F>
std::string expect_error(F&& stmt, const std::vector<std::string>& parts) {
  try {
    stmt();
  } catch (const Error& e) {
    std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  missing: " << p;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected vild::Error, got: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected vild::Error, nothing thrown";
  return "";
}

}  // namespace vild::demo_test
