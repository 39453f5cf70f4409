// envs/rng.h: numpy.random.RandomState-compatible random stream, seeded as gym 0.10.5 seeds it.
//
// gym.utils.seeding: create_seed(s) = s mod 2^64 -> SHA-512 of its decimal string -> the first 8
// digest bytes as a little-endian uint64 -> split into uint32 words (least significant first, the
// high word dropped if 0) -> MT19937 init_by_array. Draws follow numpy's legacy algorithms
// (random_sample, polar Box-Muller randn with its cached second value, masked rejection randint).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vild::envs {

/// SHA-512 digest of a byte string (used by gym's hash_seed)
std::array<uint8_t, 64> sha512(const std::string& message);

/// the uint32 key gym passes to init_by_array for env.seed(seed)
std::vector<uint32_t> gym_seed_key(uint64_t seed);

class NumpyRandom {
 public:
  NumpyRandom();  // seeded as init_by_array({0})

  /// numpy RandomState(key) via init_by_array
  void seed_by_array(const std::vector<uint32_t>& key);
  /// gym's env.seed(seed)
  void seed_gym(uint64_t seed) { seed_by_array(gym_seed_key(seed)); }

  uint32_t next_u32();
  /// numpy random_sample(): a double in [0, 1) with 53 random bits
  double random_sample();
  /// numpy uniform(lo, hi)
  double uniform(double lo, double hi) { return lo + (hi - lo) * random_sample(); }
  /// numpy randn() (legacy polar method; caches the second value)
  double randn();
  /// numpy randint(lo, hi), hi exclusive
  int64_t randint(int64_t lo, int64_t hi);

  /// full state as text (for checkpoints); from_string restores it exactly
  std::string to_string() const;
  void from_string(const std::string& state);

 private:
  void twist();
  std::array<uint32_t, 624> mt_{};
  int pos_ = 624;
  bool has_gauss_ = false;
  double gauss_ = 0.0;
};

}  // namespace vild::envs
