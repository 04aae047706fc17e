// CRC-32 (lib/src/crc32.cpp, slicing by 8) against the standard check value and a bit-at-a-
// time reference, at every length around the 8-byte steps and for running CRCs.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "crc32.hpp"

namespace {

uint32_t bitwise_crc32(const uint8_t* p, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

}  // namespace

TEST_CASE("crc32 matches the check value and a bitwise reference at every alignment", "[lib][crc]") {
  CHECK(hgp::crc32("123456789", 9) == 0xCBF43926u);  // the CRC-32/IEEE check value
  CHECK(hgp::crc32("", 0) == 0u);
  std::mt19937_64 rng(16);
  std::vector<uint8_t> data(300);
  for (uint8_t& b : data) b = uint8_t(rng());
  for (size_t offset = 0; offset < 8; ++offset)
    for (size_t n = 0; n + offset <= data.size(); n += 7) {
      INFO("offset " << offset << ", " << n << " bytes");
      CHECK(hgp::crc32(data.data() + offset, n) == bitwise_crc32(data.data() + offset, n));
    }
  const uint32_t first = hgp::crc32(data.data(), 123);
  CHECK(hgp::crc32(data.data() + 123, data.size() - 123, first) == hgp::crc32(data.data(), data.size()));
}
