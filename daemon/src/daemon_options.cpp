#include "daemon_options.hpp"

#include <cstdio>
#include <thread>

#include "flag_parser.hpp"

namespace hgpd {

const char* daemon_usage() {
  return "usage: hgpd --model MODEL [options]\n"
         "Serves long-term probabilistic rollouts of a hybrid GP model over LCM:\n"
         "requests on HGP_ROLLOUT_REQUEST, replies on each request's reply channel,\n"
         "status on HGP_STATUS every second. SIGINT/SIGTERM drain and exit 0;\n"
         "SIGHUP reloads MODEL (a bad file keeps the old model serving).\n"
         "Several hgpd on one request channel share the work: each request is served by\n"
         "one of them (daemon/README.md, \"Running several daemons\").\n"
         "\n"
         "  --model PATH           model file (required)\n"
         "  --lcm-url URL          default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n"
         "  --reply-lcm-url URL    publish replies on another URL (default: --lcm-url)\n"
         "  --request-channel C    channel requests come on (default HGP_ROLLOUT_REQUEST)\n"
         "  --status-channel C     channel of the status and the group's announcements\n"
         "                         (default HGP_STATUS)\n"
         "  --max-horizon N        largest horizon a request may ask (default 100)\n"
         "  --max-components N     mixture components per step, hard cap (default 4)\n"
         "  --mc-samples N         guard samples per segment and step (default and limit 256)\n"
         "  --min-mc-samples N     degrading never goes below this (default 32)\n"
         "  --workers N            worker threads, each with its own workspace (default: cores)\n"
         "  --queue N              bounded queue length (default 4 x workers)\n"
         "  --deadline-ms MS       deadline of requests that give none (default 1000)\n"
         "  --delivery-margin-ms MS  time kept free after publishing a reply for its transit\n"
         "                         and the client's decoding (default 1; more for remote clients)\n"
         "  --status-period S      seconds between status messages (default 1); the group\n"
         "                         drops a daemon after 3 periods without one\n"
         "  --pin-workers          worker i runs on the i-th CPU hgpd may use (taskset\n"
         "                         chooses them), so two workers never share a core\n"
         "  --realtime-priority P  workers at SCHED_FIFO priority P (1..98), the receive thread\n"
         "                         at P + 1: no normal thread preempts a rollout (needs root or\n"
         "                         CAP_SYS_NICE; a long deadline then holds its core that long)\n"
         "  --quiet                log only errors\n";
}

int parse_daemon_options(int argc, char** argv, DaemonOptions* o, std::string* error) {
  hgp::FlagParser flags(argc, argv, {"quiet", "pin-workers"});
  if (flags.help_requested()) {
    std::fputs(daemon_usage(), stdout);
    return 1;
  }
  int32_t workers = 0, queue = 0;
  bool ok = flags.get_string("model", &o->model_path) && flags.get_string("lcm-url", &o->lcm_url) &&
            flags.get_string("reply-lcm-url", &o->reply_lcm_url) &&
            flags.get_string("request-channel", &o->request_channel) &&
            flags.get_string("status-channel", &o->status_channel) &&
            flags.get_int("max-horizon", 1, 100000, &o->max_horizon) &&
            flags.get_int("max-components", 1, 1024, &o->max_components) &&
            flags.get_int("mc-samples", 1, 1000000, &o->mc_samples) &&
            flags.get_int("min-mc-samples", 1, 1000000, &o->min_mc_samples) &&
            flags.get_int("workers", 1, 256, &workers) &&
            flags.get_int("queue", 1, 100000, &queue) &&
            flags.get_int("deadline-ms", 1, 3600000, &o->deadline_ms) &&
            flags.get_double("delivery-margin-ms", 0, 60000, &o->delivery_margin_ms) &&
            flags.get_double("status-period", 0.01, 3600, &o->status_period_s) &&
            flags.get_int("realtime-priority", 0, 98, &o->realtime_priority) &&
            flags.get_switch("quiet", &o->quiet) && flags.get_switch("pin-workers", &o->pin_workers);
  if (ok) ok = flags.finish();
  if (!ok) {
    *error = flags.error();
    return -1;
  }
  if (o->model_path.empty()) {
    *error = "--model is required (see --help)";
    return -1;
  }
  if (!check_channel_pair(o->request_channel, o->status_channel, error)) return -1;
  if (o->min_mc_samples > o->mc_samples) o->min_mc_samples = o->mc_samples;
  o->workers = workers > 0 ? workers : int(std::max(1u, std::thread::hardware_concurrency()));
  o->queue_capacity = queue > 0 ? queue : 4 * o->workers;
  if (o->reply_lcm_url.empty()) o->reply_lcm_url = o->lcm_url;
  return 0;
}

}  // namespace hgpd
