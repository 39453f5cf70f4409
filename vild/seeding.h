// vild/seeding.h: seeds and threads for a run
#pragma once

#include <cstdint>
#include <string>

namespace vild {

/// a seed for a named random stream derived from the run's seed (splitmix64 of seed ^ hash(name)),
/// so components (env pool, evaluation envs, replay sampler, torch) never share a stream
uint64_t derive_seed(uint64_t seed, const std::string& stream);

/// seeds torch's global CPU generator
void seed_torch(uint64_t seed);

/// sets torch's intra-op threads (Debian's libtorch starts with 1); 0 = number of cores
void set_torch_threads(int threads);

}  // namespace vild

