// crc32.cpp - CRC-32 (IEEE, reflected), slicing by 8: eight tables built at compile time let
// each step fold 8 bytes with 8 lookups instead of 8 dependent ones. A model file is CRC'd
// twice on load (its sections, then the whole file), so on a large model this is most of the
// load time.
#include "crc32.hpp"

#include <array>

#include "byte_order.hpp"

namespace hgp {
namespace {

using Tables = std::array<std::array<uint32_t, 256>, 8>;

// tables[0] is the classic byte table; tables[k][n] is the CRC of byte n followed by k zeros.
constexpr Tables make_tables() {
  Tables t{};
  for (uint32_t n = 0; n < 256; ++n) {
    uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][n] = c;
  }
  for (int k = 1; k < 8; ++k)
    for (uint32_t n = 0; n < 256; ++n) t[k][n] = (t[k - 1][n] >> 8) ^ t[0][t[k - 1][n] & 0xFFu];
  return t;
}
constexpr Tables kTables = make_tables();

}  // namespace

uint32_t crc32(const void* bytes, size_t size, uint32_t crc) {
  const auto* p = static_cast<const uint8_t*>(bytes);
  crc = ~crc;
  for (; size >= 8; p += 8, size -= 8) {
    const uint32_t low = load_le<uint32_t>(p) ^ crc, high = load_le<uint32_t>(p + 4);
    crc = kTables[7][low & 0xFFu] ^ kTables[6][(low >> 8) & 0xFFu] ^ kTables[5][(low >> 16) & 0xFFu] ^
          kTables[4][low >> 24] ^ kTables[3][high & 0xFFu] ^ kTables[2][(high >> 8) & 0xFFu] ^
          kTables[1][(high >> 16) & 0xFFu] ^ kTables[0][high >> 24];
  }
  for (; size > 0; ++p, --size) crc = kTables[0][(crc ^ *p) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

}  // namespace hgp
