// model_internal.hpp - what an hgp_model handle holds: the validated file bytes in
// one 64-byte-aligned buffer, and the views into it the algorithms use.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hgp/hgp.h"
#include "model_view.hpp"

struct hgp_model {
  hgp::ModelView view;
  void* storage = nullptr;        // owns file bytes + views + derived tables (one allocation)
  size_t storage_bytes = 0;
  double* derived = nullptr;      // every GP's gp_linearise arrays, then the shared-kernel arrays of
                                  // the GPs that have them (shared_kernel.hpp)
};
