// tests/envs/h5_test_util.h: a tiny HDF5 reader for the VILD trajectory files (tests only).
//
// The files hold float datasets expert_states [n, ds], expert_actions [n, da], expert_masks [n]
// (or [n, 1]) and expert_rewards [n] (or [n, 1]). Everything is read as double. The envs library
// stays HDF5-free; only the test binary links libhdf5.
#pragma once

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace vild::test {

/// one 1-D or 2-D numeric dataset read as row-major doubles
struct H5Array {
  std::vector<double> values;
  std::vector<hsize_t> dims;
  size_t rows() const { return dims.empty() ? 0 : static_cast<size_t>(dims[0]); }
  size_t cols() const {
    size_t c = 1;
    for (size_t i = 1; i < dims.size(); ++i) c *= static_cast<size_t>(dims[i]);
    return c;
  }
};

/// reads dataset `name` of file `path` as doubles; throws std::runtime_error naming what failed
inline H5Array read_h5_array(const std::string& path, const std::string& name) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by the exception below
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("read_h5_array: cannot open HDF5 file " + path);
  const hid_t dset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (dset < 0) {
    H5Fclose(file);
    throw std::runtime_error("read_h5_array: " + path + " has no dataset '" + name + "'");
  }
  const hid_t space = H5Dget_space(dset);
  const int rank = H5Sget_simple_extent_ndims(space);
  H5Array out;
  if (rank >= 1 && rank <= 2) {
    out.dims.resize(static_cast<size_t>(rank));
    H5Sget_simple_extent_dims(space, out.dims.data(), nullptr);
    out.values.resize(out.rows() * out.cols());
  }
  herr_t status = -1;
  if (!out.values.empty())
    status = H5Dread(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data());
  H5Sclose(space);
  H5Dclose(dset);
  H5Fclose(file);
  if (rank < 1 || rank > 2)
    throw std::runtime_error("read_h5_array: " + path + ":" + name + " has rank " +
                             std::to_string(rank) + ", expected 1 or 2");
  if (status < 0 && !out.values.empty())
    throw std::runtime_error("read_h5_array: cannot read " + path + ":" + name + " as double");
  return out;
}

}  // namespace vild::test
