// sampler.hpp - seeded, deterministic random numbers for the rollout's Monte Carlo
// guard samples. No global state: each (request seed, stream) pair names one
// independent generator, so a step/segment's draw does not depend on how many
// numbers other steps consumed, and the same request gives bit-identical results.
#pragma once

#include <cstddef>
#include <cstdint>

#include "seed_mix.hpp"

namespace hgp {

// xoshiro256** (Blackman & Vigna 2018), seeded from (seed, stream) through SplitMix64.
class Rng {
 public:
  Rng(uint64_t seed, uint64_t stream);

  uint64_t next_u64();
  // Uniform in the open interval (0, 1), 53 random bits.
  double uniform_open();
  // n independent standard normals by the ziggurat (ziggurat.hpp). Each normal takes one
  // word (a few more in 1.5 % of draws) and nothing is cached, so the output
  // depends only on the generator state and calls concatenate: normals(out, n) then
  // normals(out + n, m) gives exactly what normals(out, n + m) gives. The table and the
  // slow draws use libm's exp and log: bit-identical with the same libm, not across libms.
  void normals(double* out, size_t n);

 private:
  uint64_t s_[4];
};

}  // namespace hgp
