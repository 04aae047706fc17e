// The scratch arena: a push that does not fit fails, and so does every later push of the
// scope (callers that push several arrays check only the last one), until released.
#include <catch2/catch.hpp>

#include "arena.hpp"

TEST_CASE("after a push that does not fit, later pushes fail until the scope ends", "[lib][arena]") {
  alignas(64) static unsigned char memory[1024];
  hgp::ScratchArena arena(memory, sizeof(memory));
  {
    hgp::ScratchScope scope(arena);
    CHECK(arena.push<double>(8) != nullptr);
    CHECK(arena.push<double>(1000) == nullptr);  // 8000 bytes: does not fit
    CHECK(arena.push<double>(1) == nullptr);     // would fit, but the scope has failed
  }
  CHECK(arena.used() == 0);
  CHECK(arena.push<double>(8) != nullptr);  // a new scope starts clean
  CHECK(arena.high_water() == 64);  // the failed scope did not count as used
}
