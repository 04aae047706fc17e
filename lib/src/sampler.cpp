// sampler.cpp - SplitMix64 seeding, xoshiro256** and ziggurat normals.
#include "sampler.hpp"

#include <cmath>
#include <cstring>

#include "ziggurat.hpp"

namespace hgp {

namespace {

inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

inline uint64_t xoshiro_next(uint64_t (&s)[4]) {
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

}  // namespace

Rng::Rng(uint64_t seed, uint64_t stream) {
  // Two SplitMix64 chains mixed together: nearby (seed, stream) pairs give unrelated states.
  uint64_t seed_state = seed;
  uint64_t stream_state = stream ^ 0xD1B54A32D192ED03ull;
  uint64_t mixed = splitmix64(&seed_state) ^ rotl(splitmix64(&stream_state), 17);
  for (auto& word : s_) word = splitmix64(&mixed);
  // xoshiro's only bad state is all zeros; SplitMix64 outputs make it practically
  // impossible, but make it impossible by construction.
  if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;
}

uint64_t Rng::next_u64() { return xoshiro_next(s_); }

double Rng::uniform_open() {
  // (k + 0.5) / 2^53 for k in [0, 2^53): never 0 or 1.
  return (double(next_u64() >> 11) + 0.5) * 0x1.0p-53;
}

namespace {

uint64_t bits_of(double value) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

double double_of(uint64_t bits) {
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// The top 53 bits of a word as a uniform in (0, 1), like uniform_open.
double uniform_of(uint64_t word) { return (double(word >> 11) + 0.5) * 0x1.0p-53; }

// One word's layer (bits 0-7), sign (bit 8, moved to the sign bit) and point in the
// layer (bits 11-63); true when the point is inside the curve, the common case.
inline bool fast_normal(const Ziggurat& zig, uint64_t word, double* z, uint64_t* sign) {
  const int layer = int(word & 0xFF);
  *sign = (word & 0x100) << 55;
  *z = uniform_of(word) * zig.edge[layer];
  return *z < zig.edge[layer + 1];
}

// Finishes a draw whose word missed the fast test: the tail (layer 0) or the wedge of
// its layer, and on rejection whole new draws. Out of line so that the fast loop keeps
// the generator state in registers.
[[gnu::noinline]] double slow_normal(Rng& rng, const Ziggurat& zig, uint64_t word) {
  for (;;) {
    double z;
    uint64_t sign;
    if (fast_normal(zig, word, &z, &sign)) return double_of(bits_of(z) ^ sign);
    const int layer = int(word & 0xFF);
    if (layer == 0) {  // beyond r (Marsaglia 1964): r + a, a ~ exp(-r a - a^2 / 2)
      double a, b;
      do {
        a = -std::log(rng.uniform_open()) / Ziggurat::kTailStart;
        b = -std::log(rng.uniform_open());
      } while (2 * b < a * a);
      return double_of(bits_of(Ziggurat::kTailStart + a) ^ sign);
    }
    // The wedge between x[layer + 1] and x[layer]: is a uniform height in the layer under f(z)?
    const double height =
        zig.height[layer] + rng.uniform_open() * (zig.height[layer + 1] - zig.height[layer]);
    if (height < std::exp(-0.5 * z * z)) return double_of(bits_of(z) ^ sign);
    word = rng.next_u64();
  }
}

}  // namespace

void Rng::normals(double* out, size_t n) {
  const Ziggurat& zig = ziggurat();
  size_t k = 0;
  while (k < n) {
    uint64_t s[4] = {s_[0], s_[1], s_[2], s_[3]};  // in registers for the fast loop
    uint64_t word = 0;
    bool missed = false;
    for (; k < n; ++k) {
      word = xoshiro_next(s);
      double z;
      uint64_t sign;
      if (!fast_normal(zig, word, &z, &sign)) {
        missed = true;
        break;
      }
      out[k] = double_of(bits_of(z) ^ sign);  // a branch on the sign would mispredict half the time
    }
    for (int i = 0; i < 4; ++i) s_[i] = s[i];
    if (missed) out[k++] = slow_normal(*this, zig, word);
  }
}

}  // namespace hgp
