// The batch request's propagation names (protocol/propagation.hpp): every valid value has a
// name that parses back to it, nothing else is valid or parses.
#include <catch2/catch.hpp>

#include "propagation.hpp"

TEST_CASE("propagation names round-trip and nothing else is a propagation", "[daemon][propagation]") {
  for (const int32_t value : {HGP_PROPAGATE_UNSCENTED, HGP_PROPAGATE_CENTRE_VARIANCE, HGP_PROPAGATE_LINEARISED}) {
    INFO(value);
    CHECK(hgpd::is_propagation(value));
    int8_t parsed = -1;
    REQUIRE(hgpd::parse_propagation(hgpd::propagation_name(value), &parsed));
    CHECK(parsed == value);
    CHECK_THAT(hgpd::propagation_names(), Catch::Contains(hgpd::propagation_name(value)));
  }
  CHECK(std::string(hgpd::propagation_name(HGP_PROPAGATE_LINEARISED)) == "linearised");
  CHECK(std::string(hgpd::propagation_names()) == "unscented|centre|linearised");
  for (const int32_t bad : {-1, 3, 127}) {
    CHECK_FALSE(hgpd::is_propagation(bad));
    CHECK(std::string(hgpd::propagation_name(bad)) == "unknown");
  }
  int8_t parsed = 7;
  CHECK_FALSE(hgpd::parse_propagation("ukf", &parsed));
  CHECK_FALSE(hgpd::parse_propagation("unknown", &parsed));
  CHECK_FALSE(hgpd::parse_propagation("", &parsed));
  CHECK(parsed == 7);
}
