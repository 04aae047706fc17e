// hgp-client - sends one rollout request to hgpd over LCM and prints or writes the
// predicted mixture, or (--status) prints the daemons that announce themselves. Exit
// codes: 0 ok or degraded, 1 an error status from hgpd, 2 bad flags or scenario, 3 no
// reply (no status) in time, 4 deadline truncated (mixture written).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <vector>
#include <sstream>
#include <string>

#include "flag_parser.hpp"
#include "group_protocol.hpp"
#include "lcm_url.hpp"
#include "mixture_output.hpp"
#include "output_file.hpp"
#include "printable_text.hpp"
#include "request_builder.hpp"
#include "response_encoder.hpp"
#include "rollout_client.hpp"
#include "status_reader.hpp"
#include "scenario.hpp"

namespace {

const char* kUsage =
    "usage: hgp-client --scenario S.json [options]\n"
    "       hgp-client --status [--status-channel C] [--lcm-url URL] [--timeout-ms MS]\n"
    "Asks hgpd for one long-term probabilistic rollout of the scenario and prints the\n"
    "mixture as CSV (or writes --out FILE.csv / FILE.json). --status listens to the\n"
    "daemons' announcements instead and prints each group, one line per daemon.\n"
    "\n"
    "  --scenario PATH       scenario JSON (x0_mean, x0_cov, horizon, dt, policy) (required)\n"
    "  --lcm-url URL         default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n"
    "  --reply-lcm-url URL   where hgpd publishes replies (default: --lcm-url)\n"
    "  --request-channel C   hgpd --request-channel (default HGP_ROLLOUT_REQUEST)\n"
    "  --status              print the daemons heard on --status-channel and exit\n"
    "  --status-channel C    hgpd --status-channel (default HGP_STATUS)\n"
    "  --timeout-ms MS       give up after this long without a reply (default 5000)\n"
    "  --out PATH            write the mixture to PATH: .json for JSON, else CSV\n"
    "  --seed N              random stream of the rollout (default 0)\n"
    "  --initial-mode M      mode of p(x0), -1 = the model's prior (default -1)\n"
    "  --mc-samples N        guard samples per segment and step (default: hgpd's)\n"
    "  --max-components N    mixture components per step (default: hgpd's)\n"
    "  --horizon N           override the scenario's horizon\n"
    "  --deadline-ms MS      compute budget (default: hgpd's --deadline-ms)\n"
    "  --quiet               no summary line on stderr\n"
    "Exit: 0 ok or degraded, 1 error status, 2 bad input, 3 timeout, 4 deadline truncated.\n";

struct StatusListener {
  std::map<int64_t, hgpd::PeerStatus> members;  // latest status by daemon id
  int64_t malformed = 0;
  int64_t longest_period_us = 0;
  static void on_status(const lcm_recv_buf_t* rbuf, const char*, void* user) {
    StatusListener* self = static_cast<StatusListener*>(user);
    hgpd::PeerStatus s;
    const char* why = "";
    if (!hgpd::read_status(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, &s, &why)) {
      ++self->malformed;
      return;
    }
    self->members[s.daemon_id] = s;
    self->longest_period_us = std::max(self->longest_period_us, s.status_period_us);
  }
};

const char* membership_name(hgpd::Membership m) {
  return m == hgpd::Membership::kServing ? "serving" : m == hgpd::Membership::kJoining ? "joining" : "leaving";
}

// Listens until every daemon has had a period and a bit to be heard (after the first
// status), at most timeout_ms; prints one line per daemon, grouped by request channel.
int print_group_status(const std::string& url, const std::string& channel, int timeout_ms) {
  lcm_t* lcm = lcm_create(url.c_str());
  if (!lcm) {
    std::fprintf(stderr, "hgp-client: cannot open LCM at %s\n", url.c_str());
    return 2;
  }
  StatusListener listener;
  lcm_subscription_t* sub = lcm_subscribe(lcm, channel.c_str(), &StatusListener::on_status, &listener);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point give_up = Clock::now() + std::chrono::milliseconds(timeout_ms);
  Clock::time_point first = Clock::time_point::max();
  for (;;) {
    const Clock::time_point now = Clock::now();
    if (first == Clock::time_point::max() && !listener.members.empty()) first = now;
    Clock::time_point end = give_up;
    if (first != Clock::time_point::max())
      end = std::min(give_up, first + std::chrono::microseconds(listener.longest_period_us * 11 / 10 + 20000));
    if (now >= end) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - now).count();
    lcm_handle_timeout(lcm, int(std::max<int64_t>(1, left)));
  }
  lcm_unsubscribe(lcm, sub);
  lcm_destroy(lcm);
  if (listener.members.empty()) {
    std::fprintf(stderr, "hgp-client: no hgpd status on %s within %d ms%s\n", channel.c_str(), timeout_ms,
                 listener.malformed ? " (only statuses of another hgpd version)" : "");
    return 3;
  }
  std::map<std::string, std::vector<const hgpd::PeerStatus*>> groups;
  for (const auto& [id, s] : listener.members) groups[s.request_channel].push_back(&s);
  for (const auto& [request_channel, members] : groups) {
    std::printf("group on %s (status %s): %zu daemons\n", hgp::printable_text(request_channel).c_str(),
                channel.c_str(), members.size());
    for (const hgpd::PeerStatus* s : members)
      std::printf("  daemon %s %s model %s crc32 %08llx n_x %d n_u %d limits horizon %d components %d "
                  "mc_samples %d; workers %d queue %d/%d; received %lld served %lld not_owner %lld "
                  "overloaded %lld rejected %lld; sees %d members; p99 %.2f ms; uptime %.1f s\n",
                  hgpd::format_daemon_id(s->daemon_id).c_str(), membership_name(s->membership),
                  hgp::printable_text(s->model_name).c_str(), static_cast<unsigned long long>(s->model_checksum),
                  s->n_x, s->n_u, s->max_horizon, s->max_components, s->max_mc_samples, s->workers,
                  s->queue_depth, s->queue_capacity, static_cast<long long>(s->received),
                  static_cast<long long>(s->served), static_cast<long long>(s->not_owner),
                  static_cast<long long>(s->overloaded), static_cast<long long>(s->rejected), s->group_size,
                  double(s->latency_p99_us) * 1e-3, double(s->uptime_us) * 1e-6);
  }
  if (listener.malformed)
    std::printf("(%lld status messages of another hgpd version ignored)\n",
                static_cast<long long>(listener.malformed));
  return 0;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  hgp::FlagParser flags(argc, argv, {"quiet", "status"});
  if (flags.help_requested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::string scenario_path, out_path, url = hgpd::kDefaultLcmUrl, reply_url;
  std::string request_channel = hgpd::kRequestChannel, status_channel = hgpd::kStatusChannel;
  bool status = false;
  int32_t timeout_ms = 5000, deadline_ms = 0;
  bool quiet = false;
  hgpd::RequestOptions options;
  int64_t seed = 0;
  const bool ok = flags.get_string("scenario", &scenario_path) && flags.get_string("lcm-url", &url) &&
                  flags.get_string("reply-lcm-url", &reply_url) &&
                  flags.get_string("request-channel", &request_channel) &&
                  flags.get_string("status-channel", &status_channel) && flags.get_switch("status", &status) &&
                  flags.get_int("timeout-ms", 1, 3600000, &timeout_ms) &&
                  flags.get_string("out", &out_path) &&
                  flags.get_int("seed", INT64_MIN, INT64_MAX, &seed) &&
                  flags.get_int("initial-mode", -1, 1 << 20, &options.initial_mode) &&
                  flags.get_int("mc-samples", 1, 1000000, &options.mc_samples) &&
                  flags.get_int("max-components", 1, 1024, &options.max_components) &&
                  flags.get_int("horizon", 1, 100000, &options.horizon) &&
                  flags.get_int("deadline-ms", 1, 2000000, &deadline_ms) &&
                  flags.get_switch("quiet", &quiet) && flags.finish();
  if (!ok) {
    std::fprintf(stderr, "hgp-client: %s\n", flags.error().c_str());
    return 2;
  }
  if (!hgpd::is_valid_channel_name(status_channel.data(), status_channel.size())) {
    std::fprintf(stderr, "hgp-client: --status-channel '%s' must be 1..63 printable bytes "
                 "without spaces\n", hgp::printable_text(status_channel).c_str());
    return 2;
  }
  if (status) {
    std::string url_error;
    hgpd::UdpmUrl parsed;
    if (!hgpd::parse_udpm_url(url, &parsed, &url_error)) {
      std::fprintf(stderr, "hgp-client: %s\n", url_error.c_str());
      return 2;
    }
    return print_group_status(url, status_channel, timeout_ms);
  }
  if (scenario_path.empty()) {
    std::fprintf(stderr, "hgp-client: --scenario is required (see --help)\n");
    return 2;
  }
  if (!hgpd::is_valid_channel_name(request_channel.data(), request_channel.size())) {
    std::fprintf(stderr, "hgp-client: --request-channel '%s' must be 1..63 printable bytes "
                 "without spaces\n", hgp::printable_text(request_channel).c_str());
    return 2;
  }
  options.seed = seed;
  options.deadline_us = deadline_ms * 1000;
  if (reply_url.empty()) reply_url = url;

  hgp::Scenario scenario;
  std::string error;
  if (!out_path.empty() && out_path != "-" && !hgp::check_output_path(out_path, &error)) {
    std::fprintf(stderr, "hgp-client: %s\n", error.c_str());
    return 2;
  }
  if (!hgp::read_scenario(scenario_path, &scenario, &error)) {
    std::fprintf(stderr, "hgp-client: %s\n", error.c_str());
    return 2;
  }
  hgp::rollout_request_t request = hgpd::build_request(scenario, options);

  hgpd::RolloutClient client;
  client.set_request_channel(request_channel);
  if (!client.open(url, reply_url, &error)) {
    std::fprintf(stderr, "hgp-client: %s\n", error.c_str());
    return 2;
  }
  // A reply larger than the kernel buffer is lost silently: say so before waiting.
  const int64_t expected = int64_t(hgpd::max_response_bytes(
      request.n_x, request.horizon, options.max_components > 0 ? options.max_components : 4));
  const int64_t granted = client.recv_buffer_granted();
  if (granted >= 0 && granted < hgpd::recv_buffer_needed(expected))
    std::fprintf(stderr,
                 "hgp-client: warning: kernel receive buffer %lld B is small for a reply of up "
                 "to %lld B; add recv_buf_size=4194304 to the URL and raise net.core.rmem_max\n",
                 static_cast<long long>(granted), static_cast<long long>(expected));

  hgpd::RolloutResponse response;
  if (!client.call(&request, timeout_ms, &response, &error)) {
    std::fprintf(stderr, "hgp-client: %s\n", error.c_str());
    return 3;
  }
  using hgpd::ResponseStatus;
  const bool has_mixture = response.status == ResponseStatus::kOk ||
                           response.status == ResponseStatus::kDegraded ||
                           response.status == ResponseStatus::kDeadlineTruncated;
  if (!has_mixture) {
    std::fprintf(stderr, "hgp-client: %s: %s\n", hgpd::response_status_name(response.status),
                 hgp::printable_text(response.message, 400).c_str());
    return 1;
  }
  if (out_path.empty() || out_path == "-") {
    hgpd::write_mixture_csv(response, std::cout);
  } else {
    std::ostringstream out;
    if (ends_with(out_path, ".json"))
      hgpd::write_mixture_json(response, out);
    else
      hgpd::write_mixture_csv(response, out);
    if (!hgp::write_output_file(out_path, out.str(), &error)) {
      std::fprintf(stderr, "hgp-client: %s\n", error.c_str());
      return 2;
    }
  }
  if (!quiet || response.status != ResponseStatus::kOk)
    std::fprintf(stderr,
                 "hgp-client: %s%s%s: %d steps, model %s crc32 %08llx, compute %lld us, queue %lld us, "
                 "daemon %s\n",
                 hgpd::response_status_name(response.status), response.message.empty() ? "" : ": ",
                 hgp::printable_text(response.message, 400).c_str(), response.n_steps() - 1,
                 hgp::printable_text(response.model_name).c_str(),
                 static_cast<unsigned long long>(response.model_checksum),
                 static_cast<long long>(response.compute_us),
                 static_cast<long long>(response.queue_us),
                 hgpd::format_daemon_id(response.daemon_id).c_str());
  return response.status == ResponseStatus::kDeadlineTruncated ? 4 : 0;
}
