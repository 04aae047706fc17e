// The degradation ladder (hgp_rung_next): samples halved to the floor, then the
// centre-point variance, then the component budget off, then the components halved to 1,
// then nothing.
#include <catch2/catch.hpp>

#include <vector>

#include "hgp/hgp.h"

TEST_CASE("the ladder goes samples, centre variance, components, then stops", "[lib][ladder]") {
  hgp_rung r{256, 0, 4, 0};
  std::vector<hgp_rung> seen;
  while (hgp_rung_next(&r, 48, &r)) seen.push_back(r);
  REQUIRE(seen.size() == 6);
  CHECK(seen[0].mc_samples == 128);
  CHECK(seen[1].mc_samples == 64);
  CHECK(seen[2].mc_samples == 48);  // the floor, not 32
  CHECK(seen[2].variance_at_centre == 0);
  CHECK(seen[3].variance_at_centre == 1);
  CHECK(seen[3].max_segments == 4);
  CHECK(seen[4].max_segments == 2);
  CHECK(seen[5].max_segments == 1);
  CHECK(seen[5].mc_samples == 48);
  // At the cheapest rung nothing is written.
  hgp_rung out{7, 7, 7, 7};
  CHECK(hgp_rung_next(&r, 48, &out) == 0);
  CHECK(out.mc_samples == 7);
  CHECK(hgp_rung_next(nullptr, 1, &out) == 0);
  CHECK(hgp_rung_next(&r, 1, nullptr) == 0);
}

TEST_CASE("a floor above the samples goes straight to the variance", "[lib][ladder]") {
  hgp_rung r{16, 0, 2, 0};
  REQUIRE(hgp_rung_next(&r, 32, &r));
  CHECK(r.mc_samples == 16);
  CHECK(r.variance_at_centre == 1);
}

TEST_CASE("a component budget goes off after the centre variance, before the cap", "[lib][ladder]") {
  hgp_rung r{64, 0, 8, 8};
  std::vector<hgp_rung> seen;
  while (hgp_rung_next(&r, 32, &r)) seen.push_back(r);
  REQUIRE(seen.size() == 6);
  CHECK(seen[0].mc_samples == 32);
  CHECK(seen[0].component_budget == 8);
  CHECK(seen[1].variance_at_centre == 1);
  CHECK(seen[1].component_budget == 8);
  CHECK(seen[2].component_budget == 0);  // one Gaussian per mode
  CHECK(seen[2].max_segments == 8);
  CHECK(seen[3].max_segments == 4);
  CHECK(seen[5].max_segments == 1);
  CHECK(seen[5].component_budget == 0);
}
