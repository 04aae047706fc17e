// hgp-client - sends one rollout request to hgpd over LCM and prints or writes the
// predicted mixture. Exit codes: 0 ok or degraded, 1 an error status from hgpd,
// 2 bad flags or scenario, 3 no reply in time, 4 deadline truncated (mixture written).
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "flag_parser.hpp"
#include "lcm_url.hpp"
#include "mixture_output.hpp"
#include "output_file.hpp"
#include "printable_text.hpp"
#include "request_builder.hpp"
#include "response_encoder.hpp"
#include "rollout_client.hpp"
#include "scenario.hpp"

namespace {

const char* kUsage =
    "usage: hgp-client --scenario S.json [options]\n"
    "Asks hgpd for one long-term probabilistic rollout of the scenario and prints the\n"
    "mixture as CSV (or writes --out FILE.csv / FILE.json).\n"
    "\n"
    "  --scenario PATH       scenario JSON (x0_mean, x0_cov, horizon, dt, policy) (required)\n"
    "  --lcm-url URL         default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n"
    "  --reply-lcm-url URL   where hgpd publishes replies (default: --lcm-url)\n"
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

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  hgp::FlagParser flags(argc, argv, {"quiet"});
  if (flags.help_requested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::string scenario_path, out_path, url = hgpd::kDefaultLcmUrl, reply_url;
  int32_t timeout_ms = 5000, deadline_ms = 0;
  bool quiet = false;
  hgpd::RequestOptions options;
  int64_t seed = 0;
  const bool ok = flags.get_string("scenario", &scenario_path) && flags.get_string("lcm-url", &url) &&
                  flags.get_string("reply-lcm-url", &reply_url) &&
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
  if (scenario_path.empty()) {
    std::fprintf(stderr, "hgp-client: --scenario is required (see --help)\n");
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
                 "hgp-client: %s%s%s: %d steps, model %s crc32 %08llx, compute %lld us, queue %lld us\n",
                 hgpd::response_status_name(response.status), response.message.empty() ? "" : ": ",
                 hgp::printable_text(response.message, 400).c_str(), response.n_steps() - 1,
                 hgp::printable_text(response.model_name).c_str(),
                 static_cast<unsigned long long>(response.model_checksum),
                 static_cast<long long>(response.compute_us),
                 static_cast<long long>(response.queue_us));
  return response.status == ResponseStatus::kDeadlineTruncated ? 4 : 0;
}
