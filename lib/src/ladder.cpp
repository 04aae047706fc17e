// ladder.cpp - the degradation ladder (hgp_rung_next): the one definition of which rung
// is cheaper than which, for pacing (pacing.cpp) and hgpd's admission. The order is the
// cheapest loss of accuracy first (BENCHMARKS.md, section 4).
#include "hgp/hgp.h"

extern "C" int32_t hgp_rung_next(const hgp_rung* rung, int32_t min_mc_samples, hgp_rung* next) {
  if (!rung || !next) return 0;
  hgp_rung r = *rung;
  if (r.mc_samples > min_mc_samples)
    r.mc_samples = r.mc_samples / 2 > min_mc_samples ? r.mc_samples / 2 : min_mc_samples;
  else if (r.variance_at_centre == 0)
    r.variance_at_centre = 1;
  else if (r.component_budget != 0)
    r.component_budget = 0;
  else if (r.max_segments > 1)
    r.max_segments /= 2;
  else
    return 0;
  *next = r;
  return 1;
}
