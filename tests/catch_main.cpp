#define CATCH_CONFIG_MAIN
// GCC 12 in the sanitizer build (-O1, -fsanitize=address,undefined) warns inside libstdc++'s
// std::regex, which Catch2's implementation includes, that a std::function may be used
// uninitialized: a false positive in the standard library's code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <catch2/catch.hpp>
#pragma GCC diagnostic pop
