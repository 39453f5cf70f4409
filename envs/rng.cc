#include "envs/rng.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vild::envs {

namespace {

constexpr std::array<uint64_t, 80> kSha512K = {
    0x428a2f98d728ae22ULL, 0x7137449123ef65cdULL, 0xb5c0fbcfec4d3b2fULL, 0xe9b5dba58189dbbcULL,
    0x3956c25bf348b538ULL, 0x59f111f1b605d019ULL, 0x923f82a4af194f9bULL, 0xab1c5ed5da6d8118ULL,
    0xd807aa98a3030242ULL, 0x12835b0145706fbeULL, 0x243185be4ee4b28cULL, 0x550c7dc3d5ffb4e2ULL,
    0x72be5d74f27b896fULL, 0x80deb1fe3b1696b1ULL, 0x9bdc06a725c71235ULL, 0xc19bf174cf692694ULL,
    0xe49b69c19ef14ad2ULL, 0xefbe4786384f25e3ULL, 0x0fc19dc68b8cd5b5ULL, 0x240ca1cc77ac9c65ULL,
    0x2de92c6f592b0275ULL, 0x4a7484aa6ea6e483ULL, 0x5cb0a9dcbd41fbd4ULL, 0x76f988da831153b5ULL,
    0x983e5152ee66dfabULL, 0xa831c66d2db43210ULL, 0xb00327c898fb213fULL, 0xbf597fc7beef0ee4ULL,
    0xc6e00bf33da88fc2ULL, 0xd5a79147930aa725ULL, 0x06ca6351e003826fULL, 0x142929670a0e6e70ULL,
    0x27b70a8546d22ffcULL, 0x2e1b21385c26c926ULL, 0x4d2c6dfc5ac42aedULL, 0x53380d139d95b3dfULL,
    0x650a73548baf63deULL, 0x766a0abb3c77b2a8ULL, 0x81c2c92e47edaee6ULL, 0x92722c851482353bULL,
    0xa2bfe8a14cf10364ULL, 0xa81a664bbc423001ULL, 0xc24b8b70d0f89791ULL, 0xc76c51a30654be30ULL,
    0xd192e819d6ef5218ULL, 0xd69906245565a910ULL, 0xf40e35855771202aULL, 0x106aa07032bbd1b8ULL,
    0x19a4c116b8d2d0c8ULL, 0x1e376c085141ab53ULL, 0x2748774cdf8eeb99ULL, 0x34b0bcb5e19b48a8ULL,
    0x391c0cb3c5c95a63ULL, 0x4ed8aa4ae3418acbULL, 0x5b9cca4f7763e373ULL, 0x682e6ff3d6b2b8a3ULL,
    0x748f82ee5defb2fcULL, 0x78a5636f43172f60ULL, 0x84c87814a1f0ab72ULL, 0x8cc702081a6439ecULL,
    0x90befffa23631e28ULL, 0xa4506cebde82bde9ULL, 0xbef9a3f7b2c67915ULL, 0xc67178f2e372532bULL,
    0xca273eceea26619cULL, 0xd186b8c721c0c207ULL, 0xeada7dd6cde0eb1eULL, 0xf57d4f7fee6ed178ULL,
    0x06f067aa72176fbaULL, 0x0a637dc5a2c898a6ULL, 0x113f9804bef90daeULL, 0x1b710b35131c471bULL,
    0x28db77f523047d84ULL, 0x32caab7b40c72493ULL, 0x3c9ebe0a15c9bebcULL, 0x431d67c49c100d4cULL,
    0x4cc5d4becb3e42b6ULL, 0x597f299cfc657e2aULL, 0x5fcb6fab3ad6faecULL, 0x6c44198c4a475817ULL};

inline uint64_t rotr(uint64_t x, int n) { return (x >> n) | (x << (64 - n)); }

}  // namespace

std::array<uint8_t, 64> sha512(const std::string& message) {
  std::array<uint64_t, 8> h = {0x6a09e667f3bcc908ULL, 0xbb67ae8584caa73bULL, 0x3c6ef372fe94f82bULL,
                               0xa54ff53a5f1d36f1ULL, 0x510e527fade682d1ULL, 0x9b05688c2b3e6c1fULL,
                               0x1f83d9abfb41bd6bULL, 0x5be0cd19137e2179ULL};
  // pad: 0x80, zeros, 128-bit big-endian bit length; total a multiple of 128 bytes
  std::vector<uint8_t> data(message.begin(), message.end());
  const uint64_t bit_len = static_cast<uint64_t>(message.size()) * 8;
  data.push_back(0x80);
  while (data.size() % 128 != 112) data.push_back(0);
  for (int i = 0; i < 8; ++i) data.push_back(0);
  for (int i = 7; i >= 0; --i) data.push_back(static_cast<uint8_t>(bit_len >> (8 * i)));

  std::array<uint64_t, 80> w{};
  for (size_t block = 0; block < data.size(); block += 128) {
    for (int t = 0; t < 16; ++t) {
      uint64_t v = 0;
      for (int b = 0; b < 8; ++b) v = (v << 8) | data[block + 8 * t + b];
      w[t] = v;
    }
    for (int t = 16; t < 80; ++t) {
      const uint64_t s0 = rotr(w[t - 15], 1) ^ rotr(w[t - 15], 8) ^ (w[t - 15] >> 7);
      const uint64_t s1 = rotr(w[t - 2], 19) ^ rotr(w[t - 2], 61) ^ (w[t - 2] >> 6);
      w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    uint64_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int t = 0; t < 80; ++t) {
      const uint64_t s1 = rotr(e, 14) ^ rotr(e, 18) ^ rotr(e, 41);
      const uint64_t ch = (e & f) ^ (~e & g);
      const uint64_t t1 = hh + s1 + ch + kSha512K[t] + w[t];
      const uint64_t s0 = rotr(a, 28) ^ rotr(a, 34) ^ rotr(a, 39);
      const uint64_t maj = (a & b) ^ (a & c) ^ (b & c);
      const uint64_t t2 = s0 + maj;
      hh = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += hh;
  }
  std::array<uint8_t, 64> out{};
  for (int i = 0; i < 8; ++i)
    for (int b = 0; b < 8; ++b) out[8 * i + b] = static_cast<uint8_t>(h[i] >> (56 - 8 * b));
  return out;
}

std::vector<uint32_t> gym_seed_key(uint64_t seed) {
  // hash_seed: int.from_bytes(sha512(str(seed)).digest()[:8], 'little') (via struct '<II')
  const auto digest = sha512(std::to_string(seed));
  uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | digest[i];
  // _int_list_from_bigint: uint32 words, least significant first
  std::vector<uint32_t> key;
  if (value == 0) return {0};
  while (value > 0) {
    key.push_back(static_cast<uint32_t>(value & 0xffffffffULL));
    value >>= 32;
  }
  return key;
}

NumpyRandom::NumpyRandom() { seed_by_array({0}); }

void NumpyRandom::seed_by_array(const std::vector<uint32_t>& key) {
  // init_genrand(19650218)
  mt_[0] = 19650218U;
  for (int i = 1; i < 624; ++i)
    mt_[i] = 1812433253U * (mt_[i - 1] ^ (mt_[i - 1] >> 30)) + static_cast<uint32_t>(i);
  // init_by_array
  const int key_len = static_cast<int>(key.size());
  int i = 1, j = 0;
  for (int k = (624 > key_len ? 624 : key_len); k > 0; --k) {
    mt_[i] = (mt_[i] ^ ((mt_[i - 1] ^ (mt_[i - 1] >> 30)) * 1664525U)) + key[j] +
             static_cast<uint32_t>(j);
    ++i;
    ++j;
    if (i >= 624) {
      mt_[0] = mt_[623];
      i = 1;
    }
    if (j >= key_len) j = 0;
  }
  for (int k = 623; k > 0; --k) {
    mt_[i] = (mt_[i] ^ ((mt_[i - 1] ^ (mt_[i - 1] >> 30)) * 1566083941U)) -
             static_cast<uint32_t>(i);
    ++i;
    if (i >= 624) {
      mt_[0] = mt_[623];
      i = 1;
    }
  }
  mt_[0] = 0x80000000U;
  pos_ = 624;
  has_gauss_ = false;
  gauss_ = 0.0;
}

void NumpyRandom::twist() {
  constexpr uint32_t kUpper = 0x80000000U, kLower = 0x7fffffffU, kMatrix = 0x9908b0dfU;
  for (int k = 0; k < 624; ++k) {
    const uint32_t y = (mt_[k] & kUpper) | (mt_[(k + 1) % 624] & kLower);
    mt_[k] = mt_[(k + 397) % 624] ^ (y >> 1) ^ ((y & 1U) ? kMatrix : 0U);
  }
  pos_ = 0;
}

uint32_t NumpyRandom::next_u32() {
  if (pos_ >= 624) twist();
  uint32_t y = mt_[pos_++];
  y ^= (y >> 11);
  y ^= (y << 7) & 0x9d2c5680U;
  y ^= (y << 15) & 0xefc60000U;
  y ^= (y >> 18);
  return y;
}

double NumpyRandom::random_sample() {
  const uint32_t a = next_u32() >> 5, b = next_u32() >> 6;
  return (a * 67108864.0 + b) / 9007199254740992.0;
}

double NumpyRandom::randn() {
  if (has_gauss_) {
    has_gauss_ = false;
    return gauss_;
  }
  double x1, x2, r2;
  do {
    x1 = 2.0 * random_sample() - 1.0;
    x2 = 2.0 * random_sample() - 1.0;
    r2 = x1 * x1 + x2 * x2;
  } while (r2 >= 1.0 || r2 == 0.0);
  const double f = std::sqrt(-2.0 * std::log(r2) / r2);
  gauss_ = f * x1;
  has_gauss_ = true;
  return f * x2;
}

int64_t NumpyRandom::randint(int64_t lo, int64_t hi) {
  if (hi <= lo) throw std::invalid_argument("randint: empty range [" + std::to_string(lo) + ", " +
                                            std::to_string(hi) + ")");
  const uint64_t rng = static_cast<uint64_t>(hi - lo - 1);
  if (rng == 0) return lo;
  uint64_t mask = rng;
  for (int s = 1; s < 64; s <<= 1) mask |= mask >> s;
  uint64_t v;
  if (rng <= 0xffffffffULL) {
    do {
      v = next_u32() & mask;
    } while (v > rng);
  } else {
    do {
      v = ((static_cast<uint64_t>(next_u32()) << 32) | next_u32()) & mask;
    } while (v > rng);
  }
  return lo + static_cast<int64_t>(v);
}

std::string NumpyRandom::to_string() const {
  std::ostringstream os;
  os.precision(17);
  os << "mt19937";
  for (uint32_t v : mt_) os << ' ' << v;
  os << ' ' << pos_ << ' ' << (has_gauss_ ? 1 : 0) << ' ' << std::hexfloat << gauss_;
  return os.str();
}

void NumpyRandom::from_string(const std::string& state) {
  std::istringstream is(state);
  std::string tag;
  is >> tag;
  if (tag != "mt19937")
    throw std::invalid_argument("NumpyRandom::from_string: state does not start with 'mt19937'");
  for (auto& v : mt_) is >> v;
  int has = 0;
  std::string gauss;
  is >> pos_ >> has >> gauss;
  if (!is || pos_ < 0 || pos_ > 624)
    throw std::invalid_argument("NumpyRandom::from_string: truncated or corrupt state");
  has_gauss_ = has != 0;
  gauss_ = std::strtod(gauss.c_str(), nullptr);
}

}  // namespace vild::envs
