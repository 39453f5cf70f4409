// vild/hdf5_format.h: checks of HDF5 file bytes against the HDF5 file format specification, for
// what libhdf5 1.10 reads without bounds checks (each found by
// tests/reliability/h5_fuzz_fuzztest.cc). No libhdf5 here: vild/hdf5_file.cc asks libhdf5 for the
// layout and the offsets, these read the bytes themselves.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vild::hdf5 {

/// sizes of the file's addresses and lengths, its user block (where address 0 is) and its size
struct FileLayout {
  size_t addr_size = 8, length_size = 8;
  uint64_t base = 0, size = 0;
};

/// little-endian unsigned integer of n (<= 8) bytes at p
uint64_t read_le(const unsigned char* p, size_t n);

/// bytes [at, at + n) of the file, or false if they are not all inside it
bool read_bytes(const std::string& path, uint64_t at, size_t n, std::vector<unsigned char>* out);

/// The variable-length string element at address `element` of the file `path`, checked as the
/// format specification lays it out: the element is a 4-byte length, the global heap
/// collection's address and a 4-byte object index; the collection starts "GCOL", version 1, its
/// size; then objects of (2-byte index, 2-byte reference count, 4 reserved, size, data padded to
/// 8 bytes). Returns "" if the element refers to an object of at least its length inside the
/// collection and the walk over every object ends exactly at the collection's end, else what is
/// wrong.
std::string vlen_string_heap_problem(const std::string& path, const FileLayout& layout,
                                     uint64_t element);

}  // namespace vild::hdf5
