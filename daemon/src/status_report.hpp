// status_report.hpp - the HGP_STATUS message (hgp.daemon_status_t) from the daemon's
// counters, and the group announcement (group_membership.hpp); built on the main thread
// every status period and when the group asks (allocation is fine there).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "daemon_stats.hpp"
#include "serving_model.hpp"
#include "status_reader.hpp"

namespace hgpd {

struct StatusContext {
  const ServingModel* model = nullptr;
  int64_t uptime_us = 0;
  int workers = 0;
  int queue_capacity = 0;
  int queue_depth = 0;
  int64_t recv_buf_requested = 0;
  int64_t recv_buf_granted = 0;
  std::string request_channel;
  Membership membership = Membership::kServing;
  int64_t status_period_us = 1000000;
  int group_size = 1;
  // The latency figures to send; null: take the period from stats (the periodic status).
  // Extra announcements (joins, leaves) repeat the last period's instead of cutting one.
  const LatencyPercentiles* latency = nullptr;
  // More drop counters appended to the reject reasons (the UDP receive path's).
  std::vector<std::pair<const char*, int64_t>> extra_counts;
};

// Encoded hgp.daemon_status_t; takes the latency period from stats unless context.latency.
std::vector<uint8_t> encode_status(const StatusContext& context, DaemonStats* stats);

}  // namespace hgpd
