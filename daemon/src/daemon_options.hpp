// daemon_options.hpp - hgpd's flags and their defaults.
#pragma once

#include <string>

#include "channels.hpp"
#include "lcm_url.hpp"

namespace hgpd {

struct DaemonOptions {
  std::string model_path;
  std::string lcm_url = kDefaultLcmUrl;
  std::string reply_lcm_url;    // empty = lcm_url
  std::string request_channel = kRequestChannel;  // one group of daemons per channel
  std::string status_channel = kStatusChannel;    // announcements, heard by the group
  int max_horizon = 100;        // steps a request may ask for
  int max_components = 4;       // mixture components per step (hard cap)
  int mc_samples = 256;         // guard samples per segment and step (default and limit)
  int workers = 0;              // 0 = the machine's cores
  int queue_capacity = 0;       // 0 = 4 x workers
  int deadline_ms = 1000;       // default deadline when a request gives none
  int min_mc_samples = 32;      // degrading never goes below this many guard samples
  double status_period_s = 1.0; // HGP_STATUS period
  bool quiet = false;
  bool pin_workers = false;     // worker i on the i-th CPU hgpd may use (mod their count)
  int realtime_priority = 0;    // SCHED_FIFO priority of the workers (receive thread +1); 0 = normal
  double delivery_margin_ms = 1.0; // kept free for the reply's transit and decoding
};

// Parses argv into *options. Returns 0 to run, 1 for --help (usage printed), or -1 with
// a one-line *error.
int parse_daemon_options(int argc, char** argv, DaemonOptions* options, std::string* error);
const char* daemon_usage();

}  // namespace hgpd
