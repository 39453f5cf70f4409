// vild/hdf5_file.h: the one place vild touches HDF5 (its C API), torch-free. Files are read as
// numeric arrays (any integer or float type, converted to double), scalar strings and root-group
// attributes; written as float32/int32 datasets and scalar attributes. HDF5's own error printing
// is silenced while a file is open; errors are vild::Error naming the file, with HDF5's innermost
// message appended.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vild::hdf5 {

/// what the errors of unreadable files suggest
inline constexpr const char* kRecreateHint = "re-create or re-download the file";

/// a dataset read as double values, row-major, with its shape
struct NumericArray {
  std::vector<uint64_t> dims;
  std::vector<double> values;
};

/// "[d0, d1, ...]"
std::string shape_string(const std::vector<uint64_t>& dims);

/// true when `path` carries the HDF5 signature
bool is_hdf5_file(const std::string& path);

/// (reading a file in a child process first: vild/hdf5_probe.h)

/// a file opened read-only
class ReadFile {
 public:
  /// throws "<path>: cannot open the HDF5 file, it is truncated or corrupt ..." if it cannot
  explicit ReadFile(const std::string& path);
  ~ReadFile();
  ReadFile(const ReadFile&) = delete;
  ReadFile& operator=(const ReadFile&) = delete;

  const std::string& path() const { return path_; }
  /// true if the root group has a link named key
  bool has(const std::string& key) const;
  /// the names of the root group's links, comma-separated ("none" if empty, "?" if unreadable)
  std::string keys() const;
  /// reads a numeric dataset that exists (check has() first); throws naming the file and key
  NumericArray read_numeric(const std::string& key) const;
  /// reads a scalar string dataset; false if it cannot be opened or is not one
  bool read_string(const std::string& key, std::string* out) const;

  /// root-group attributes; false when absent, throws when present but unreadable as the type
  bool attr_string(const char* name, std::string* out) const;
  /// numeric, or a string holding a number
  bool attr_double(const char* name, double* out) const;
  /// integer (exact), or a float / numeric string (truncated)
  bool attr_int64(const char* name, int64_t* out) const;

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

/// a new file (an existing one is truncated); call close() to finish it
class WriteFile {
 public:
  /// throws "<path>: cannot create the HDF5 file ..." if it cannot
  explicit WriteFile(const std::string& path);
  /// closes without reporting (after an error)
  ~WriteFile();
  WriteFile(const WriteFile&) = delete;
  WriteFile& operator=(const WriteFile&) = delete;

  /// a float32 (little-endian) dataset of the given shape
  void write_f32(const char* key, const std::vector<uint64_t>& dims, const float* data);
  /// an int32 (little-endian) dataset of the given shape
  void write_i32(const char* key, const std::vector<uint64_t>& dims, const int32_t* data);
  /// scalar root-group attributes: UTF-8 string, float64, int64
  void attr_string(const char* name, const std::string& value);
  void attr_f64(const char* name, double value);
  void attr_i64(const char* name, int64_t value);
  /// flushes and closes; throws "<path>: cannot finish writing the HDF5 file ..." on failure
  void close();

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vild::hdf5
