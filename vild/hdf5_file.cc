#include "vild/hdf5_file.h"

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>

#include "vild/error.h"
#include "vild/hdf5_format.h"

namespace vild::hdf5 {

namespace {

// owns one HDF5 identifier
class H5Id {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Id() = default;
  H5Id(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~H5Id() {
    if (id_ >= 0) closer_(id_);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // closes now and reports whether closing succeeded (a file close flushes)
  bool close() {
    herr_t status = id_ >= 0 ? closer_(id_) : 0;
    id_ = -1;
    return status >= 0;
  }
  void reset(hid_t id, Closer closer) {
    close();
    id_ = id;
    closer_ = closer;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// silences HDF5's automatic error-stack printing for its lifetime
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* data) {
  if (n == 0 && err != nullptr && err->desc != nullptr)
    *static_cast<std::string*>(data) = err->desc;
  return 0;
}

// " (HDF5: <innermost error>)" from the current error stack, or ""
std::string hdf5_detail() {
  std::string desc;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &desc);
  if (desc.empty()) return "";
  return " (HDF5: " + desc + ")";
}

std::string type_class_name(H5T_class_t cls) {
  switch (cls) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_STRING:
      return "string";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_COMPOUND:
      return "compound";
    case H5T_REFERENCE:
      return "reference";
    case H5T_ENUM:
      return "enum";
    case H5T_VLEN:
      return "variable-length";
    case H5T_ARRAY:
      return "array";
    default:
      return "unknown";
  }
}

// reads a scalar string from an attribute (is_attr) or a dataset; false if it is not one
bool read_scalar_string(hid_t obj, bool is_attr, std::string* out) {
  H5Id type(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose);
  H5Id space(is_attr ? H5Aget_space(obj) : H5Dget_space(obj), H5Sclose);
  if (!type.valid() || !space.valid() || H5Tget_class(type.get()) != H5T_STRING) return false;
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return false;
  H5Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
  if (H5Tis_variable_str(type.get()) > 0) {
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* buf = nullptr;
    herr_t status = is_attr ? H5Aread(obj, mem.get(), &buf)
                            : H5Dread(obj, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &buf);
    if (status < 0) return false;
    *out = buf != nullptr ? buf : "";
    if (buf != nullptr) H5free_memory(buf);
    return true;
  }
  size_t size = H5Tget_size(type.get());
  std::string buf(size + 1, '\0');
  H5Tset_size(mem.get(), size + 1);
  H5Tset_strpad(mem.get(), H5T_STR_NULLTERM);
  herr_t status = is_attr ? H5Aread(obj, mem.get(), buf.data())
                          : H5Dread(obj, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  if (status < 0) return false;
  buf.resize(std::strlen(buf.c_str()));
  *out = buf;
  return true;
}

// ---- checks libhdf5 1.10 leaves out (each found by tests/reliability/h5_fuzz_fuzztest.cc; the
// byte-level ones in vild/hdf5_format.h) ----

FileLayout file_layout(hid_t file) {
  FileLayout l;
  H5Id fcpl(H5Fget_create_plist(file), H5Pclose);
  hsize_t userblock = 0;
  if (fcpl.valid()) {
    H5Pget_sizes(fcpl.get(), &l.addr_size, &l.length_size);
    if (H5Pget_userblock(fcpl.get(), &userblock) >= 0) l.base = userblock;
  }
  hsize_t size = 0;
  if (H5Fget_filesize(file, &size) >= 0) l.size = size;
  return l;
}

// H5Dread follows a variable-length string's global-heap reference without bounds checks (a
// corrupt reference or heap collection made it crash or loop forever), so a scalar vlen string
// dataset's reference is checked first (vlen_string_heap_problem). A dataset that is not stored
// contiguously cannot be checked and is reported so.
std::string vlen_string_reference_problem(const std::string& path, hid_t file, hid_t ds) {
  const haddr_t offset = H5Dget_offset(ds);
  if (offset == HADDR_UNDEF)
    return "it is not stored contiguously, so its heap reference cannot be checked";
  return vlen_string_heap_problem(path, file_layout(file), offset);
}

}  // namespace

std::string shape_string(const std::vector<uint64_t>& dims) {
  std::string s = "[";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + "]";
}

bool is_hdf5_file(const std::string& path) {
  QuietHdf5 quiet;
  return H5Fis_hdf5(path.c_str()) > 0;
}

// ---------------------------------------------------------------------------------------------
// reading

struct ReadFile::Impl {
  QuietHdf5 quiet;  // declared first: silent until the file and groups are closed
  H5Id file;
  mutable H5Id root;  // opened by the first attribute read
  hid_t root_group(const std::string& path) const {
    if (!root.valid()) {
      root.reset(H5Gopen2(file.get(), "/", H5P_DEFAULT), H5Gclose);
      VILD_CHECK(root.valid(), path, ": cannot open the root group", hdf5_detail(), "; ",
                 kRecreateHint);
    }
    return root.get();
  }
};

ReadFile::ReadFile(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  impl_->file.reset(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  VILD_CHECK(impl_->file.valid(), path, ": cannot open the HDF5 file, it is truncated or corrupt",
             hdf5_detail(), "; ", kRecreateHint);
}

ReadFile::~ReadFile() {
  if (impl_) {
    impl_->root.close();
    impl_->file.close();
  }
}

bool ReadFile::has(const std::string& key) const {
  return H5Lexists(impl_->file.get(), key.c_str(), H5P_DEFAULT) > 0;
}

std::string ReadFile::keys() const {
  const hid_t file = impl_->file.get();
  H5G_info_t info;
  if (H5Gget_info(file, &info) < 0) return "?";
  std::string keys;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t len =
        H5Lget_name_by_idx(file, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) continue;
    std::string name(static_cast<size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(file, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<size_t>(len));
    keys += (keys.empty() ? "" : ", ") + name;
  }
  return keys.empty() ? "none" : keys;
}

NumericArray ReadFile::read_numeric(const std::string& key) const {
  const std::string& path = path_;
  H5Id ds(H5Dopen2(impl_->file.get(), key.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) {
    throw Error(detail::concat(path, ": cannot open '", key, "' as a dataset", hdf5_detail(),
                               "; the file may be corrupt, ", kRecreateHint));
  }
  H5Id type(H5Dget_type(ds.get()), H5Tclose);
  H5Id space(H5Dget_space(ds.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    throw Error(detail::concat(path, ": cannot read the type or shape of '", key, "'",
                               hdf5_detail(), "; the file may be corrupt, ", kRecreateHint));
  }
  H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
    throw Error(detail::concat(path, ": '", key, "' has type ", type_class_name(cls),
                               ", expected a numeric (float or integer) array"));
  }
  NumericArray out;
  int ndims = H5Sget_simple_extent_ndims(space.get());
  if (ndims < 0) {
    throw Error(detail::concat(path, ": cannot read the shape of '", key, "'", hdf5_detail(), "; ",
                               kRecreateHint));
  }
  std::vector<hsize_t> dims(static_cast<size_t>(ndims));
  if (ndims > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  out.dims.assign(dims.begin(), dims.end());
  // a corrupt shape (2^63 rows) gives this error, not std::bad_alloc: the values must fit in the
  // file, allowing for compression (deflate expands at most ~1032x)
  const uint64_t file_bytes = file_layout(impl_->file.get()).size;
  const uint64_t limit =
      std::min<uint64_t>(std::numeric_limits<uint64_t>::max() / 2048, file_bytes) * 2048;
  const size_t type_size = std::max<size_t>(1, H5Tget_size(type.get()));
  hsize_t count = 1;
  bool fits = true;
  for (hsize_t d : dims) {
    if (d != 0 && count > limit / d) fits = false;
    count = fits ? count * d : 0;
  }
  if (!fits || count > limit / type_size) {
    throw Error(detail::concat(path, ": '", key, "' declares the shape ", shape_string(out.dims),
                               ", more values than a file of ", file_bytes,
                               " bytes can hold; the file is corrupt, ", kRecreateHint));
  }
  out.values.resize(static_cast<size_t>(count));
  if (count > 0 &&
      H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()) < 0) {
    throw Error(detail::concat(path, ": cannot read '", key, "' ", shape_string(out.dims),
                               ": the file is truncated or corrupt", hdf5_detail(), "; ",
                               kRecreateHint));
  }
  return out;
}

bool ReadFile::read_string(const std::string& key, std::string* out) const {
  H5Id ds(H5Dopen2(impl_->file.get(), key.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) return false;
  H5Id type(H5Dget_type(ds.get()), H5Tclose);
  if (type.valid() && H5Tis_variable_str(type.get()) > 0) {
    const std::string problem = vlen_string_reference_problem(path_, impl_->file.get(), ds.get());
    if (!problem.empty()) {
      throw Error(detail::concat(path_, ": cannot read the string '", key, "': ", problem,
                                 "; the file is corrupt, ", kRecreateHint));
    }
  }
  return read_scalar_string(ds.get(), false, out);
}

bool ReadFile::attr_string(const char* name, std::string* out) const {
  const hid_t group = impl_->root_group(path_);
  if (H5Aexists(group, name) <= 0) return false;
  H5Id attr(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || !read_scalar_string(attr.get(), true, out)) {
    throw Error(detail::concat(path_, ": attribute '", name,
                               "' is not a readable scalar string; rewrite the file with vild"));
  }
  return true;
}

bool ReadFile::attr_double(const char* name, double* out) const {
  const hid_t group = impl_->root_group(path_);
  if (H5Aexists(group, name) <= 0) return false;
  H5Id attr(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
  H5Id type(attr.valid() ? H5Aget_type(attr.get()) : -1, H5Tclose);
  H5Id space(attr.valid() ? H5Aget_space(attr.get()) : -1, H5Sclose);
  bool ok = type.valid() && space.valid() && H5Sget_simple_extent_npoints(space.get()) == 1;
  if (ok) {
    H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
      ok = H5Aread(attr.get(), H5T_NATIVE_DOUBLE, out) >= 0;
    } else if (cls == H5T_STRING) {
      std::string text;
      ok = read_scalar_string(attr.get(), true, &text);
      char* end = nullptr;
      if (ok) *out = std::strtod(text.c_str(), &end);
      ok = ok && end != text.c_str();
    } else {
      ok = false;
    }
  }
  if (!ok) {
    throw Error(detail::concat(path_, ": attribute '", name,
                               "' is not a readable scalar number; rewrite the file with vild"));
  }
  return true;
}

bool ReadFile::attr_int64(const char* name, int64_t* out) const {
  const hid_t group = impl_->root_group(path_);
  if (H5Aexists(group, name) <= 0) return false;
  {
    H5Id attr(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
    H5Id type(attr.valid() ? H5Aget_type(attr.get()) : -1, H5Tclose);
    H5Id space(attr.valid() ? H5Aget_space(attr.get()) : -1, H5Sclose);
    if (type.valid() && space.valid() && H5Tget_class(type.get()) == H5T_INTEGER &&
        H5Sget_simple_extent_npoints(space.get()) == 1) {
      long long value = 0;
      if (H5Aread(attr.get(), H5T_NATIVE_LLONG, &value) >= 0) {
        *out = static_cast<int64_t>(value);
        return true;
      }
    }
  }
  double value = 0;  // a float or string attribute
  attr_double(name, &value);
  *out = static_cast<int64_t>(value);
  return true;
}

// ---------------------------------------------------------------------------------------------
// writing

struct WriteFile::Impl {
  QuietHdf5 quiet;
  H5Id file;
  H5Id root;  // opened by the first attribute written
  hid_t root_group(const std::string& path) {
    if (!root.valid()) {
      root.reset(H5Gopen2(file.get(), "/", H5P_DEFAULT), H5Gclose);
      VILD_CHECK(root.valid(), path, ": cannot open the root group", hdf5_detail());
    }
    return root.get();
  }
  void dataset(const std::string& path, const char* key, const std::vector<uint64_t>& shape,
               hid_t file_type, hid_t mem_type, const void* data) {
    const std::vector<hsize_t> dims(shape.begin(), shape.end());
    H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
    H5Id ds(
        H5Dcreate2(file.get(), key, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
        H5Dclose);
    if (!ds.valid() || H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
      throw Error(detail::concat(path, ": cannot write dataset '", key, "'", hdf5_detail(),
                                 "; check the disk space and permissions"));
    }
  }
  void attr_number(const std::string& path, const char* name, hid_t file_type, hid_t mem_type,
                   const void* value) {
    const hid_t group = root_group(path);
    H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id attr(H5Acreate2(group, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!attr.valid() || H5Awrite(attr.get(), mem_type, value) < 0) {
      throw Error(detail::concat(path, ": cannot write attribute '", name, "'", hdf5_detail()));
    }
  }
};

WriteFile::WriteFile(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  impl_->file.reset(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  VILD_CHECK(impl_->file.valid(), path, ": cannot create the HDF5 file", hdf5_detail(),
             "; check that the folder exists and is writable");
}

WriteFile::~WriteFile() {
  if (impl_) {
    impl_->root.close();
    impl_->file.close();
  }
}

void WriteFile::write_f32(const char* key, const std::vector<uint64_t>& dims, const float* data) {
  impl_->dataset(path_, key, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, data);
}

void WriteFile::write_i32(const char* key, const std::vector<uint64_t>& dims, const int32_t* data) {
  impl_->dataset(path_, key, dims, H5T_STD_I32LE, H5T_NATIVE_INT32, data);
}

void WriteFile::attr_string(const char* name, const std::string& value) {
  const hid_t group = impl_->root_group(path_);
  H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), value.size() + 1);
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id attr(H5Acreate2(group, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), value.c_str()) < 0) {
    throw Error(detail::concat(path_, ": cannot write attribute '", name, "'", hdf5_detail()));
  }
}

void WriteFile::attr_f64(const char* name, double value) {
  impl_->attr_number(path_, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void WriteFile::attr_i64(const char* name, int64_t value) {
  impl_->attr_number(path_, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void WriteFile::close() {
  impl_->root.close();
  VILD_CHECK(impl_->file.close(), path_, ": cannot finish writing the HDF5 file", hdf5_detail(),
             "; check the disk space");
}

}  // namespace vild::hdf5
