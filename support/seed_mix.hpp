// seed_mix.hpp - SplitMix64 (Steele, Lea, Flood 2014), the one seed mixer of hgp: nearby seeds
// (trial 1, 2, 3, ...) give unrelated streams. Header-only, so the runtime can use it too.
#pragma once

#include <cstdint>

namespace hgp {

constexpr uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;

// SplitMix64's finaliser: a bijective mix of one word.
constexpr uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One step of the generator: advances *state and returns the mixed word.
inline uint64_t splitmix64(uint64_t* state) { return mix64(*state += kGoldenGamma); }

// The first output of a generator seeded with `seed` (a stateless seed-to-seed mix).
constexpr uint64_t splitmix64_first(uint64_t seed) { return mix64(seed + kGoldenGamma); }

}  // namespace hgp
