// propagation.hpp - the batch request's propagation (rollout_batch_request_t's PROPAGATE_*,
// the runtime's hgp_propagation): which values are valid, and the names hgp-bench and
// hgp-plan take on their command lines and print.
#pragma once

#include <cstdint>
#include <string>

#include "hgp/hgp.h"

namespace hgpd {

// True for HGP_PROPAGATE_UNSCENTED, _CENTRE_VARIANCE and _LINEARISED.
bool is_propagation(int32_t value);
// "unscented", "centre" or "linearised"; "unknown" for anything else.
const char* propagation_name(int32_t value);
// The propagation named `name` (one of propagation_name's), or false.
bool parse_propagation(const std::string& name, int8_t* value);
// The names, for a --help text: "unscented|centre|linearised".
const char* propagation_names();

}  // namespace hgpd
