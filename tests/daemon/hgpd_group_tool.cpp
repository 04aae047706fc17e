// hgpd_group_tool - traffic for the group test (tests/daemon/test_group.sh): sends COUNT
// requests at RATE_HZ (open loop, one client) to a group of hgpd and counts, per request,
// the replies it got and, per daemon id, the replies each daemon sent. With KILL_PID it
// sends that process SIGKILL (or SIGTERM with TERM) just before request KILL_AT. Run it
// only inside a private network namespace (the URL must have ttl=0).
//   hgpd_group_tool URL SCENARIO COUNT RATE_HZ [KILL_PID KILL_AT [TERM]]
//   hgpd_group_tool junk-status URL   malformed messages on HGP_STATUS (each member must
//                                     count and ignore them)
// Prints key=value lines (sent, answered, duplicates, lost, first_lost, lost_after_kill,
// last_lost_after_kill, daemons, share.<id>); the script checks them. Exit 0, or 2 on bad
// usage or when no daemon answers the warm-up.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include <random>

#include <lcm/lcm.h>

#include "channels.hpp"
#include "clock.hpp"
#include "group_membership.hpp"
#include "lcm_url.hpp"
#include "request_builder.hpp"
#include "rollout_client.hpp"
#include "scenario.hpp"
#include "status_report.hpp"

namespace {

int usage() {
  std::fprintf(stderr, "usage: hgpd_group_tool URL SCENARIO COUNT RATE_HZ [KILL_PID KILL_AT [TERM]] |\n"
                       "       hgpd_group_tool junk-status URL\n");
  return 2;
}

// Statuses no member may act on: too short, the fingerprint alone, a real status cut in
// half, the fingerprint then random bytes, a membership outside the constants.
int junk_status(const std::string& url) {
  lcm_t* lcm = lcm_create(url.c_str());
  if (!lcm) return 2;
  hgpd::DaemonStats stats;
  stats.daemon_id = 0x5eed;
  hgpd::StatusContext c;
  c.request_channel = hgpd::kRequestChannel;
  const std::vector<uint8_t> real = hgpd::encode_status(c, &stats);
  std::vector<std::vector<uint8_t>> junk = {{1, 2, 3}, std::vector<uint8_t>(real.begin(), real.begin() + 8),
                                            std::vector<uint8_t>(real.begin(), real.begin() + long(real.size() / 2))};
  std::mt19937_64 rng(5);
  for (int i = 0; i < 20; ++i) {
    std::vector<uint8_t> r(real.begin(), real.begin() + 8);
    for (int k = 0; k < 200; ++k) r.push_back(uint8_t(rng()));
    junk.push_back(r);
  }
  std::vector<uint8_t> membership = real;
  membership[real.size() - (2 + 8 + 6 * 4 + 2 * 8) + 1] = 9;
  junk.push_back(membership);
  for (const auto& j : junk) lcm_publish(lcm, hgpd::kStatusChannel, j.data(), unsigned(j.size()));
  lcm_destroy(lcm);
  std::printf("junk_statuses=%zu\n", junk.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "junk-status") {
    hgpd::UdpmUrl parsed;
    std::string error;
    if (!hgpd::parse_udpm_url(argv[2], &parsed, &error) || parsed.ttl != 0) return usage();
    return junk_status(argv[2]);
  }
  if (argc != 5 && argc != 7 && argc != 8) return usage();
  const std::string url = argv[1];
  const long count = std::atol(argv[3]), rate = std::atol(argv[4]);
  const long kill_pid = argc >= 7 ? std::atol(argv[5]) : 0, kill_at = argc >= 7 ? std::atol(argv[6]) : -1;
  if (argc == 8 && std::string(argv[7]) != "TERM") return usage();
  const int kill_signal = argc == 8 ? SIGTERM : SIGKILL;
  hgpd::UdpmUrl parsed;
  std::string error;
  if (!hgpd::parse_udpm_url(url, &parsed, &error) || parsed.ttl != 0) {
    std::fprintf(stderr, "hgpd_group_tool: the URL must parse and have ttl=0\n");
    return 2;
  }
  if (count < 1 || rate < 1 || (argc >= 7 && (kill_pid < 2 || kill_at < 0 || kill_at >= count))) return usage();
  hgp::Scenario scenario;
  if (!hgp::read_scenario(argv[2], &scenario, &error)) {
    std::fprintf(stderr, "hgpd_group_tool: %s\n", error.c_str());
    return 2;
  }
  hgpd::RolloutClient client;
  if (!client.open(url, url, &error)) {
    std::fprintf(stderr, "hgpd_group_tool: %s\n", error.c_str());
    return 2;
  }
  hgpd::RequestOptions options;
  options.horizon = 5;  // cheap rollouts: the test is about who answers, not compute
  // Warm-up until one reply (a fresh socket's first request is lost now and then), then
  // drain whatever else came.
  bool warm = false;
  for (int i = 0; i < 5 && !warm; ++i) {
    hgp::rollout_request_t r = hgpd::build_request(scenario, options);
    hgpd::RolloutResponse reply;
    warm = client.call(&r, 1000, &reply, &error);
  }
  if (!warm) {
    std::fprintf(stderr, "hgpd_group_tool: no daemon answers: %s\n", error.c_str());
    return 2;
  }
  client.poll(100);
  client.received().clear();
  const int64_t decoded_before = client.replies_decoded();

  std::map<int64_t, long> index_of;  // request id -> index
  std::vector<int> answers(size_t(count), 0);
  std::map<int64_t, long> share;  // daemon id -> replies
  auto collect = [&]() {
    for (auto& [id, reply] : client.received()) {
      const auto found = index_of.find(id);
      if (found == index_of.end()) continue;
      ++answers[size_t(found->second)];
      ++share[reply.daemon_id];
    }
    client.received().clear();
  };
  const int64_t period_ns = 1000000000 / rate;
  const int64_t start = hgpd::monotonic_ns() + 10000000;
  for (long k = 0; k < count; ++k) {
    const int64_t due = start + k * period_ns;
    for (int64_t now = hgpd::monotonic_ns(); now < due; now = hgpd::monotonic_ns()) {
      client.poll_us((due - now) / 1000);
      collect();
    }
    if (k == kill_at) kill(pid_t(kill_pid), kill_signal);
    hgp::rollout_request_t r = hgpd::build_request(scenario, options);
    r.seed = k;
    int64_t id = 0;
    if (client.send(&r, &id, &error)) index_of[id] = k;
  }
  const int64_t grace_end = hgpd::monotonic_ns() + 1000000000;
  for (int64_t now = hgpd::monotonic_ns(); now < grace_end; now = hgpd::monotonic_ns()) {
    client.poll_us(20000);
    collect();
  }
  long answered = 0, lost = 0, lost_after_kill = 0, last_lost_after_kill = -1, first_lost = -1;
  for (long k = 0; k < count; ++k) {
    if (answers[size_t(k)] > 0) ++answered;
    if (answers[size_t(k)] > 0) continue;
    ++lost;
    if (first_lost < 0) first_lost = k;
    if (kill_at >= 0 && k >= kill_at) {
      ++lost_after_kill;
      last_lost_after_kill = k;
    }
  }
  const long duplicates = long(client.replies_decoded() - decoded_before) - answered;
  std::printf("sent=%zu\nanswered=%ld\nduplicates=%ld\nlost=%ld\nfirst_lost=%ld\nlost_after_kill=%ld\n"
              "last_lost_after_kill=%ld\nmalformed=%lld\ndaemons=%zu\n",
              index_of.size(), answered, duplicates, lost, first_lost, lost_after_kill, last_lost_after_kill,
              static_cast<long long>(client.malformed_replies()), share.size());
  for (const auto& [id, n] : share) std::printf("share.%s=%ld\n", hgpd::format_daemon_id(id).c_str(), n);
  return 0;
}
