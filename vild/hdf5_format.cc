#include "vild/hdf5_format.h"

#include <cstring>
#include <fstream>

namespace vild::hdf5 {

uint64_t read_le(const unsigned char* p, size_t n) {
  uint64_t v = 0;
  for (size_t i = 0; i < n && i < 8; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

bool read_bytes(const std::string& path, uint64_t at, size_t n, std::vector<unsigned char>* out) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(at));
  out->resize(n);
  in.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(n));
  return static_cast<size_t>(in.gcount()) == n;
}

std::string vlen_string_heap_problem(const std::string& path, const FileLayout& l,
                                     uint64_t element) {
  if (l.addr_size < 2 || l.addr_size > 8 || l.length_size < 2 || l.length_size > 8)
    return "the file declares " + std::to_string(l.addr_size) + "-byte addresses";
  std::vector<unsigned char> b;
  if (!read_bytes(path, l.base + element, 4 + l.addr_size + 4, &b))
    return "the element lies past the end of the file";
  const uint64_t length = read_le(b.data(), 4);
  const uint64_t heap = read_le(b.data() + 4, l.addr_size);
  const uint64_t index = read_le(b.data() + 4 + l.addr_size, 4);
  if (length == 0 && heap == 0) return "";  // an empty string has no heap object
  const size_t header = 8 + l.length_size;
  if (heap >= l.size || !read_bytes(path, l.base + heap, header, &b) ||
      std::memcmp(b.data(), "GCOL", 4) != 0 || b[4] != 1)
    return "its global heap address " + std::to_string(heap) +
           " does not point at a heap collection";
  const uint64_t collection = read_le(b.data() + 8, l.length_size);
  if (collection < header || collection > l.size - heap)
    return "its heap collection claims " + std::to_string(collection) + " bytes in a file of " +
           std::to_string(l.size);
  if (!read_bytes(path, l.base + heap, static_cast<size_t>(collection), &b))
    return "its heap collection is truncated";
  // libhdf5 decodes every object of the collection when it loads it (a zero-sized free-space
  // object made it loop forever), so the whole walk must end exactly at the collection's end
  const size_t object_header = 8 + l.length_size;
  bool found = false;
  uint64_t found_size = 0;
  for (uint64_t at = header; at < collection;) {
    if (collection - at < object_header) break;  // a tail too small for a header: free space
    const uint64_t id = read_le(b.data() + at, 2);
    const uint64_t size = read_le(b.data() + at + 8, l.length_size);
    const uint64_t need = id == 0 ? size : object_header + ((size + 7) & ~uint64_t{7});
    if (need < object_header || size > collection || need > collection - at)
      return "heap object " + std::to_string(id) + " at byte " + std::to_string(at) +
             " of its collection claims " + std::to_string(size) +
             " bytes, which do not fit in the collection";
    if (id != 0 && id == index) {
      found = true;
      found_size = size;
    }
    at += need;
  }
  if (!found) return "heap object " + std::to_string(index) + " is not in its collection";
  if (found_size < length)
    return "the string's length " + std::to_string(length) + " exceeds its heap object's " +
           std::to_string(found_size) + " bytes";
  return "";
}

}  // namespace vild::hdf5
