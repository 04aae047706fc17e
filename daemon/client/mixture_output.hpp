// mixture_output.hpp - a rollout reply as CSV (one row per step and component) or JSON,
// every double written so it reads back to the same bits.
#pragma once

#include <ostream>

#include "response_reader.hpp"

namespace hgpd {

// Header: step,component,mode,weight,mean0..mean{n-1},cov0_0,cov0_1,..,cov{n-1}_{n-1}
void write_mixture_csv(const RolloutResponse& response, std::ostream& out);
// {"request_id", "status", "message", "model_name", "model_checksum", "compute_us",
//  "queue_us", "mc_samples", "max_components", "n_x",
//  "steps": [{"t": 0, "components": [{"mode", "weight", "mean": [..], "cov": [[..], ..]}]}]}
void write_mixture_json(const RolloutResponse& response, std::ostream& out);

}  // namespace hgpd
