#include "vild/seeding.h"

#include <thread>

#include <ATen/Parallel.h>
#include <ATen/Context.h>

namespace vild {

uint64_t derive_seed(uint64_t seed, const std::string& stream) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a of the stream name
  for (unsigned char c : stream) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  uint64_t z = seed ^ h;  // splitmix64 finaliser
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return (z ^ (z >> 31)) & 0x7fffffffffffffffULL;
}

void seed_torch(uint64_t seed) { at::manual_seed(seed); }

void set_torch_threads(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(threads);
}

}  // namespace vild

