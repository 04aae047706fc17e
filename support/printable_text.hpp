// printable_text.hpp - text from a file or the network made safe to print in a one-line
// message: bytes outside printable ASCII (control characters, terminal escape sequences,
// NUL, bytes >= 0x80) become \xNN, and long text is cut.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace hgp {

// At most max_chars input bytes, then "...".
std::string printable_text(std::string_view text, size_t max_chars = 80);

}  // namespace hgp
