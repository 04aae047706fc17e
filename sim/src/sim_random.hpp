// The simulators' random variates: our own uniform and Box-Muller on std::mt19937_64's raw
// output, so the files are bit-identical across standard libraries for a given seed.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "seed_mix.hpp"

namespace hgp {

// Uniform in the open interval (0, 1) from 53 random bits.
inline double uniform_open(std::mt19937_64& rng) {
  return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
}

// Box-Muller (one variate per call): portable, unlike std::normal_distribution.
inline double standard_normal(std::mt19937_64& rng) {
  const double radius = std::sqrt(-2.0 * std::log(uniform_open(rng)));
  return radius * std::cos(6.283185307179586 * uniform_open(rng));
}

// Nearby seeds decorrelated by SplitMix64 (seed_mix.hpp).
constexpr std::uint64_t sim_mix(std::uint64_t z) { return splitmix64_first(z); }

// The streams a dataset's trials are drawn from, mixed into each trial's seed.
enum : std::uint64_t { kTrainStream = 1, kTestStream = 2, kPolicyStream = 3 };

}  // namespace hgp
