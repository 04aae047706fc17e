// hgpd_fault_tool - traffic for hgpd's fault tests (tests/daemon/test_fault_*.sh). Run it
// only inside a private network namespace (the URL must have ttl=0).
//   hgpd_fault_tool lc03-crash URL         the LCM 1.3.1 crash pair on HGP_ROLLOUT_REQUEST,
//                                          as raw UDP to the URL's group and port
//   hgpd_fault_tool subscribe URL SECONDS  a plain lcm_subscribe() program on the request
//                                          channel (what LCM itself does with those bytes)
//   hgpd_fault_tool burst URL SCENARIO N TIMEOUT_MS
//                                          N requests back to back; every one must be
//                                          answered ok, degraded or overloaded
//   hgpd_fault_tool nonfinite URL SCENARIO NaN, +Inf, -Inf in every double of a request:
//                                          each must be refused BAD_REQUEST
//   hgpd_fault_tool load URL SCENARIO SECONDS RATE_HZ
//                                          steady load (scripts/soak.sh): client-side latency
//                                          percentiles each minute and at the end
// Exit 0 when the check holds, 1 when not (with a reason), 2 on bad usage.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm.h>

#include "lcm_url.hpp"
#include "request_builder.hpp"
#include "response_encoder.hpp"
#include "rollout_client.hpp"
#include "scenario.hpp"
#include "udpm_receiver.hpp"
#include "wire.hpp"

namespace {

const char* const kRequestChannel = "HGP_ROLLOUT_REQUEST";

int usage() {
  std::fprintf(stderr,
               "usage: hgpd_fault_tool lc03-crash URL | subscribe URL SECONDS |\n"
               "       burst URL SCENARIO N TIMEOUT_MS | nonfinite URL SCENARIO |\n"
               "       load URL SCENARIO SECONDS RATE_HZ\n");
  return 2;
}

bool private_url(const std::string& url, hgpd::UdpmUrl* parsed) {
  std::string error;
  if (!hgpd::parse_udpm_url(url, parsed, &error)) {
    std::fprintf(stderr, "hgpd_fault_tool: %s\n", error.c_str());
    return false;
  }
  if (parsed->ttl != 0) {
    std::fprintf(stderr, "hgpd_fault_tool: the URL must have ttl=0\n");
    return false;
  }
  return true;
}

// The two datagrams of issue 9: fragment 0 of 2 of a 1000-byte message whose
// fragment_offset is 12 + strlen(channel) + 1, a few payload bytes; then an 8-byte LC03
// datagram (magic and the same sequence number only).
int lc03_crash(const std::string& url) {
  hgpd::UdpmUrl u;
  if (!private_url(url, &u)) return 2;
  sockaddr_in to;
  const int fd = hgpd::open_multicast_sender(u, &to);  // private_url: ttl=0
  const uint32_t seqno = 4242;
  const size_t channel = std::strlen(kRequestChannel);
  std::vector<uint8_t> first(20 + channel + 1 + 6, 0xAB);
  hgpd::store_be32(first.data(), 0x4c433033);
  hgpd::store_be32(first.data() + 4, seqno);
  hgpd::store_be32(first.data() + 8, 1000);                         // message size
  hgpd::store_be32(first.data() + 12, uint32_t(12 + channel + 1));  // fragment offset
  first[16] = 0, first[17] = 0;                                     // fragment 0
  first[18] = 0, first[19] = 2;                                     // of 2
  std::memcpy(first.data() + 20, kRequestChannel, channel + 1);
  uint8_t second[8];
  hgpd::store_be32(second, 0x4c433033);
  hgpd::store_be32(second + 4, seqno);
  const bool ok =
      sendto(fd, first.data(), first.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)) ==
          ssize_t(first.size()) &&
      sendto(fd, second, sizeof(second), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)) == 8;
  close(fd);
  if (!ok) {
    std::perror("hgpd_fault_tool: sendto");
    return 1;
  }
  std::printf("sent LC03 fragment (%zu B, offset %zu) and an 8-byte LC03 datagram\n", first.size(),
              12 + channel + 1);
  return 0;
}

int subscribe(const std::string& url, double seconds) {
  hgpd::UdpmUrl u;
  if (!private_url(url, &u)) return 2;
  lcm_t* lcm = lcm_create(url.c_str());
  if (!lcm) return 1;
  int messages = 0;
  lcm_subscribe(lcm, kRequestChannel,
                [](const lcm_recv_buf_t*, const char*, void* user) { ++*static_cast<int*>(user); },
                &messages);
  std::printf("subscribed\n");
  std::fflush(stdout);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) lcm_handle_timeout(lcm, 50);
  std::printf("alive after %.1f s, %d messages\n", seconds, messages);
  lcm_destroy(lcm);
  return 0;
}

bool load_request(const std::string& path, hgp::rollout_request_t* request) {
  hgp::Scenario scenario;
  std::string error;
  if (!hgp::read_scenario(path, &scenario, &error)) {
    std::fprintf(stderr, "hgpd_fault_tool: %s\n", error.c_str());
    return false;
  }
  *request = hgpd::build_request(scenario, hgpd::RequestOptions());
  return true;
}

// A client that sends and hears on url; false, the reason on stderr, when it cannot open.
bool open_client(const std::string& url, hgpd::RolloutClient* client) {
  std::string error;
  if (client->open(url, url, &error)) return true;
  std::fprintf(stderr, "hgpd_fault_tool: %s\n", error.c_str());
  return false;
}

int burst(const std::string& url, const std::string& scenario, long n, int timeout_ms) {
  hgpd::UdpmUrl u;
  if (!private_url(url, &u)) return 2;
  hgp::rollout_request_t request;
  if (!load_request(scenario, &request)) return 2;
  hgpd::RolloutClient client;
  if (!open_client(url, &client)) return 1;
  std::string error;
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) {
    int64_t id = 0;
    request.seed = i;
    if (!client.send(&request, &id, &error)) {
      std::fprintf(stderr, "hgpd_fault_tool: send %ld: %s\n", i, error.c_str());
      return 1;
    }
    for (int k = 0; k < 2; ++k) client.poll(0);  // keep the reply socket drained
  }
  const double send_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (long(client.received().size()) < n && std::chrono::steady_clock::now() < deadline)
    client.poll(20);
  std::map<std::string, long> by_status;
  long bad = 0;
  for (const auto& entry : client.received()) {
    const hgpd::ResponseStatus s = entry.second.status;
    by_status[hgpd::response_status_name(s)] += 1;
    if (s != hgpd::ResponseStatus::kOk && s != hgpd::ResponseStatus::kDegraded &&
        s != hgpd::ResponseStatus::kOverloaded)
      ++bad;
  }
  const long answered = long(client.received().size());
  std::printf("burst: %ld sent in %.2f s, %ld answered", n, send_s, answered);
  for (const auto& [name, count] : by_status) std::printf(", %s %ld", name.c_str(), count);
  std::printf(", malformed replies %lld\n", static_cast<long long>(client.malformed_replies()));
  if (answered != n) {
    std::printf("FAIL: %ld requests without an answer\n", n - answered);
    return 1;
  }
  if (bad != 0) {
    std::printf("FAIL: %ld answers neither ok, degraded nor overloaded\n", bad);
    return 1;
  }
  return 0;
}

int nonfinite(const std::string& url, const std::string& scenario) {
  hgpd::UdpmUrl u;
  if (!private_url(url, &u)) return 2;
  hgp::rollout_request_t good;
  if (!load_request(scenario, &good)) return 2;
  good.n_u_bounds = good.n_u;  // so that u_min and u_max are there to poison
  good.u_min.assign(size_t(good.n_u), -100.0);
  good.u_max.assign(size_t(good.n_u), 100.0);
  hgpd::RolloutClient client;
  if (!open_client(url, &client)) return 1;
  std::string error;
  // Every double of the request, by name and a setter.
  struct Field {
    std::string name;
    double* (*at)(hgp::rollout_request_t*, size_t);
    size_t index;
  };
  std::vector<Field> fields;
  auto add = [&](const char* name, size_t count, double* (*at)(hgp::rollout_request_t*, size_t)) {
    for (size_t i = 0; i < count; ++i) fields.push_back({std::string(name) + "[" + std::to_string(i) + "]", at, i});
  };
  const size_t nx = size_t(good.n_x), nu = size_t(good.n_u), steps = size_t(good.policy_steps);
  add("x0_mean", nx, [](hgp::rollout_request_t* r, size_t i) { return &r->x0_mean[i]; });
  add("x0_cov", nx * nx, [](hgp::rollout_request_t* r, size_t i) {
    return &r->x0_cov[i / r->x0_cov.size()][i % r->x0_cov.size()];
  });
  add("K", steps * nu * nx, [](hgp::rollout_request_t* r, size_t i) {
    const size_t nx = size_t(r->n_x), nu = size_t(r->n_u);
    return &r->K[i / (nu * nx)][(i / nx) % nu][i % nx];
  });
  add("k", steps * nu, [](hgp::rollout_request_t* r, size_t i) {
    return &r->k[i / size_t(r->n_u)][i % size_t(r->n_u)];
  });
  add("S", steps * nu * nu, [](hgp::rollout_request_t* r, size_t i) {
    const size_t nu = size_t(r->n_u);
    return &r->S[i / (nu * nu)][(i / nu) % nu][i % nu];
  });
  add("u_min", nu, [](hgp::rollout_request_t* r, size_t i) { return &r->u_min[i]; });
  add("u_max", nu, [](hgp::rollout_request_t* r, size_t i) { return &r->u_max[i]; });
  add("ut_alpha", 1, [](hgp::rollout_request_t* r, size_t) { return &r->ut_alpha; });
  add("ut_beta", 1, [](hgp::rollout_request_t* r, size_t) { return &r->ut_beta; });
  add("ut_kappa", 1, [](hgp::rollout_request_t* r, size_t) { return &r->ut_kappa; });
  const double poisons[] = {NAN, INFINITY, -INFINITY};
  long refused = 0, wrong = 0;
  for (const Field& f : fields)
    for (double poison : poisons) {
      hgp::rollout_request_t r = good;
      *f.at(&r, f.index) = poison;
      hgpd::RolloutResponse reply;
      // OVERLOADED means "not looked at" (the values are checked when a worker takes the
      // request): ask again, as a client would.
      for (int attempt = 0; attempt < 50; ++attempt) {
        if (!client.call(&r, 3000, &reply, &error)) {
          std::printf("FAIL: %s = %g: %s\n", f.name.c_str(), poison, error.c_str());
          return 1;
        }
        if (reply.status != hgpd::ResponseStatus::kOverloaded) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (reply.status == hgpd::ResponseStatus::kBadRequest) {
        ++refused;
      } else {
        ++wrong;
        std::printf("FAIL: %s = %g answered %s: %s\n", f.name.c_str(), poison,
                    hgpd::response_status_name(reply.status), reply.message.c_str());
      }
    }
  hgp::rollout_request_t r = good;
  hgpd::RolloutResponse reply;
  if (!client.call(&r, 3000, &reply, &error) || reply.status != hgpd::ResponseStatus::kOk) {
    std::printf("FAIL: the clean request after the poisoned ones: %s\n", error.c_str());
    return 1;
  }
  std::printf("nonfinite: %zu fields x 3 values: %ld refused BAD_REQUEST, %ld not; clean request ok\n",
              fields.size(), refused, wrong);
  return wrong == 0 ? 0 : 1;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void print_latency(const char* what, const std::vector<double>& ms) {
  std::printf("%s: %zu replies, latency p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, p99.9 %.2f ms, max %.2f ms\n",
              what, ms.size(), percentile(ms, 0.5), percentile(ms, 0.9), percentile(ms, 0.99),
              percentile(ms, 0.999), percentile(ms, 1.0));
  std::fflush(stdout);
}

int load(const std::string& url, const std::string& scenario, double seconds, double rate) {
  hgpd::UdpmUrl u;
  if (!private_url(url, &u) || rate <= 0) return 2;
  hgp::rollout_request_t request;
  if (!load_request(scenario, &request)) return 2;
  hgpd::RolloutClient client;
  if (!open_client(url, &client)) return 1;
  std::string error;
  using clock = std::chrono::steady_clock;
  const clock::time_point start = clock::now();
  const clock::time_point end =
      start + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(seconds));
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / rate));
  clock::time_point next_send = start, next_report = start + std::chrono::seconds(60);
  std::map<int64_t, clock::time_point> pending;
  std::map<std::string, long> by_status;
  std::vector<double> all_ms, minute_ms;
  long sent = 0, lost = 0;
  while (clock::now() < end || (!pending.empty() && clock::now() < end + std::chrono::seconds(2))) {
    const auto now = clock::now();
    if (now >= next_send && now < end) {
      int64_t id = 0;
      request.seed = sent;
      if (!client.send(&request, &id, &error)) {
        std::fprintf(stderr, "hgpd_fault_tool: %s\n", error.c_str());
        return 1;
      }
      pending[id] = clock::now();
      ++sent;
      next_send += period;
      if (next_send < now - std::chrono::seconds(1)) next_send = now;  // do not catch up forever
    }
    client.poll(1);
    const auto received = clock::now();
    for (auto it = client.received().begin(); it != client.received().end();) {
      const auto p = pending.find(it->first);
      if (p != pending.end()) {
        const double ms = std::chrono::duration<double, std::milli>(received - p->second).count();
        all_ms.push_back(ms);
        minute_ms.push_back(ms);
        by_status[hgpd::response_status_name(it->second.status)] += 1;
        pending.erase(p);
      }
      it = client.received().erase(it);
    }
    for (auto p = pending.begin(); p != pending.end();) {  // no reply within 2 s: lost
      if (received - p->second > std::chrono::seconds(2)) {
        ++lost;
        p = pending.erase(p);
      } else {
        ++p;
      }
    }
    if (received >= next_report) {
      char what[64];
      std::snprintf(what, sizeof(what), "load t=%.0f s", std::chrono::duration<double>(received - start).count());
      print_latency(what, minute_ms);
      minute_ms.clear();
      next_report += std::chrono::seconds(60);
    }
  }
  lost += long(pending.size());
  std::printf("load: %ld sent in %.0f s at %.0f Hz, %ld lost", sent, seconds, rate, lost);
  for (const auto& [name, count] : by_status) std::printf(", %s %ld", name.c_str(), count);
  std::printf("\n");
  print_latency("load total", all_ms);
  return lost == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string command = argv[1], url = argv[2];
  if (command == "lc03-crash" && argc == 3) return lc03_crash(url);
  if (command == "subscribe" && argc == 4) return subscribe(url, std::atof(argv[3]));
  if (command == "burst" && argc == 6)
    return burst(url, argv[3], std::atol(argv[4]), std::atoi(argv[5]));
  if (command == "nonfinite" && argc == 4) return nonfinite(url, argv[3]);
  if (command == "load" && argc == 6) return load(url, argv[3], std::atof(argv[4]), std::atof(argv[5]));
  return usage();
}
