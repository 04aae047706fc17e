// Untrusted text in messages (support/printable_text.hpp): terminal escapes, NUL and
// bytes >= 0x80 are shown as \xNN, never written raw (issue 16, item 8).
#include <catch2/catch.hpp>

#include <string>

#include "printable_text.hpp"

TEST_CASE("printable text escapes control, NUL and high bytes and cuts long text", "[lib][support]") {
  CHECK(hgp::printable_text("plain name-1") == "plain name-1");
  CHECK(hgp::printable_text("\x1b[31mred\x1b[0m") == "\\x1b[31mred\\x1b[0m");
  CHECK(hgp::printable_text(std::string("a\0b", 3)) == "a\\x00b");
  CHECK(hgp::printable_text("x\xff\x80y") == "x\\xff\\x80y");
  CHECK(hgp::printable_text("back\\slash") == "back\\\\slash");
  CHECK(hgp::printable_text("abcdef", 3) == "abc...");
  for (char c : hgp::printable_text("\t\n\r\x7f\x01"))
    CHECK((static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f));
}
