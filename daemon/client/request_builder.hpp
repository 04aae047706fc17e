// request_builder.hpp - a hgp.rollout_request_t from a scenario (hgp_io's Scenario) and
// the client's per-request options.
#pragma once

#include "hgp/rollout_request_t.hpp"
#include "scenario.hpp"

namespace hgpd {

struct RequestOptions {
  int32_t initial_mode = -1;   // -1 = the model's prior
  int32_t mc_samples = 0;      // 0 = the daemon's default
  int32_t max_components = 0;  // 0 = the daemon's default
  int32_t deadline_us = 0;     // 0 = the daemon's default
  int64_t seed = 0;
  int32_t horizon = 0;         // 0 = the scenario's
};

hgp::rollout_request_t build_request(const hgp::Scenario& scenario, const RequestOptions& options);

}  // namespace hgpd
