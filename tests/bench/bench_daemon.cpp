// bench_daemon.cpp - `hgp-bench daemon`: end-to-end latency of hgpd under N open-loop
// clients at R Hz each, over LCM.
//
// Without --lcm-url it starts its own hgpd inside a private network namespace: when the
// process is not already in one (only `lo` in /proc/net/dev) it re-executes itself under
// `unshare --net sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; exec ...'`, so
// no multicast ever leaves a namespace this program made. With --lcm-url it drives a
// daemon that is already running there (and reports no daemon CPU/RSS unless --pid); it
// refuses --lcm-url outside a private network namespace.
//
// Each client is a thread with its own RolloutClient (daemon/client/rollout_client.*): it
// sends request k at start + k / R (open loop: a late reply does not delay the next
// request, so queueing shows up in the latency instead of being hidden), and records
// each reply's arrival time against its request id. Latency = reply arrival - send.
// After the run every client waits --grace-ms for outstanding replies; what never came
// is "lost". A deadline miss is a reply later than the request's deadline or with status
// deadline-truncated; degraded and refused (overloaded) are counted from the status.
//
// --daemons N starts N hgpd on the same request channel (a group, daemon/README.md
// "Running several daemons") and reports each one's share of the replies and the
// duplicates (replies beyond the first for a request); --kill-at-ms T SIGKILLs the first
// daemon T ms into the run and reports the requests lost after it and when the last of
// them was sent (the recovery time). The ownership decision each daemon makes per
// request is timed in-process, apart from LCM.
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.hpp"
#include "clock.hpp"
#include "group_membership.hpp"
#include "output_file.hpp"
#include "private_netns.hpp"
#include "request_builder.hpp"
#include "rollout_client.hpp"
#include "scenario.hpp"
#include "stall_probe.hpp"
#include "thread_placement.hpp"
#include "wire.hpp"

namespace hgp_bench {

namespace {

using Clock = std::chrono::steady_clock;

struct DaemonBenchOptions {
  std::string model, scenario, lcm_url, hgpd, json;
  int clients = 4, rate = 20, duration = 10, workers = 2, deadline_ms = 20, mc_samples = 0;
  int grace_ms = 2000, pid = 0, horizon = 0;
  bool pin = false;
  int realtime_priority = 0;  // hgpd --realtime-priority (0 = normal scheduling)
  int daemons = 1;            // hgpd processes in the group
  int kill_at_ms = 0;         // SIGKILL the first daemon this far into the run (0 = never)
  int status_period_ms = 1000;  // hgpd --status-period
};

// A served reply past its deadline, split into what hgpd measured (queue, compute) and
// the rest (request transit and receipt, encoding, publishing, reply transit, decoding).
struct Miss {
  int64_t sent_ns, arrived_ns;
  double latency_ms, queue_ms, compute_ms;
  bool truncated;
  std::string message;  // hgpd's: what was degraded, where a truncated rollout stopped
};

struct ClientResult {
  std::vector<double> latency_ms;          // served replies (ok, degraded, truncated)
  std::vector<double> outside_ms;          // served replies: latency - hgpd's queue + compute
  std::vector<Miss> misses;
  std::vector<double> refusal_latency_ms;  // overloaded replies
  std::map<std::string, long> rungs;       // served replies by what they were computed with
  long sent = 0, received = 0, ok = 0, degraded = 0, truncated = 0, refused = 0, errors = 0;
  long late = 0, malformed = 0, send_failures = 0, unknown_ids = 0;
  long paced = 0;  // served replies whose rollout made its later steps cheaper to keep pace
  std::vector<double> paced_from;  // the step each of them began at
  long duplicates = 0;                 // replies beyond the first for a request
  std::map<int64_t, long> share;       // replies by daemon id
  std::vector<int64_t> lost_sent_ns;   // send times of the requests never answered
  std::string error;
};

struct ProcSample {
  double cpu_s = -1;
  long rss_kb = -1, hwm_kb = -1;
};

ProcSample sample_process(int pid) {
  ProcSample s;
  if (pid <= 0) return s;
  {
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const size_t close = text.rfind(')');
    if (close != std::string::npos) {
      std::istringstream rest(text.substr(close + 2));
      std::vector<std::string> fields;
      std::string w;
      while (rest >> w) fields.push_back(w);
      // fields[0] is field 3 (state); utime is field 14, stime field 15.
      if (fields.size() > 13)
        s.cpu_s = double(std::stoll(fields[11]) + std::stoll(fields[12])) / double(sysconf(_SC_CLK_TCK));
    }
  }
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_kb = std::atol(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) s.hwm_kb = std::atol(line.c_str() + 6);
  }
  return s;
}

// null for a figure that does not exist (no served reply): NaN is not JSON.
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f", v);
  return text;
}

void run_client(const DaemonBenchOptions& o, const hgp::Scenario& scenario, int index, Clock::time_point start,
                ClientResult* out) {
  const int n_cpu = int(std::max(1u, std::thread::hardware_concurrency()));
  std::string pin_error;  // best effort, as before: an unpinned client still measures
  if (o.pin) hgpd::pin_thread(pthread_self(), (n_cpu - 1 - index % n_cpu + n_cpu) % n_cpu, &pin_error);
  // A control loop that runs hgpd at real-time priority runs itself so too: above the
  // workers, so a reply is decoded when it arrives. Set before the client opens LCM,
  // whose receive thread inherits it.
  if (o.realtime_priority > 0 && !hgpd::make_realtime(pthread_self(), o.realtime_priority + 2, &out->error))
    return;
  hgpd::RolloutClient client;
  std::string error;
  if (!client.open(o.lcm_url, o.lcm_url, &error)) {
    out->error = error;
    return;
  }
  hgpd::RequestOptions ro;
  ro.mc_samples = o.mc_samples;
  ro.deadline_us = o.deadline_ms * 1000;
  ro.horizon = o.horizon;
  std::map<int64_t, int64_t> pending;  // request id -> CLOCK_MONOTONIC ns of the send
  const auto period = std::chrono::nanoseconds(int64_t(1e9 / o.rate));
  const long total = long(o.duration) * o.rate;
  // Spread the clients' phases over one period.
  const auto phase = period * index / std::max(1, o.clients);
  auto collect = [&]() {
    auto& got = client.received();
    for (auto it = got.begin(); it != got.end();) {
      auto found = pending.find(it->first);
      if (found == pending.end()) {
        ++out->unknown_ids;
      } else {
        // From the send to the reply decoded in the client's hands.
        const double ms = double(it->second.arrived_ns - found->second) * 1e-6;
        ++out->received;
        using S = hgpd::ResponseStatus;
        const S st = it->second.status;
        if (st == S::kOverloaded) {
          out->refusal_latency_ms.push_back(ms);
        } else {
          out->latency_ms.push_back(ms);
          const bool centre = it->second.message.find("centre") != std::string::npos;
          const size_t at = it->second.message.find("paced from step ");
          if (at != std::string::npos) {
            ++out->paced;
            out->paced_from.push_back(std::atof(it->second.message.c_str() + at + 16));
          }
          ++out->rungs[std::to_string(it->second.mc_samples) + " samples, " +
                       std::to_string(it->second.max_components) + " components" +
                       (centre ? ", centre variance" : "")];
        }
        ++out->share[it->second.daemon_id];
        if (st == S::kOk) ++out->ok;
        else if (st == S::kDegraded) ++out->degraded;
        else if (st == S::kDeadlineTruncated) ++out->truncated;
        else if (st == S::kOverloaded) ++out->refused;
        else ++out->errors;
        if (st != S::kOverloaded) {
          const double daemon_ms = double(it->second.queue_us + it->second.compute_us) * 1e-3;
          out->outside_ms.push_back(ms - daemon_ms);
          if (st == S::kDeadlineTruncated || ms > o.deadline_ms) {
            ++out->late;
            out->misses.push_back({found->second, it->second.arrived_ns, ms, double(it->second.queue_us) * 1e-3,
                                   double(it->second.compute_us) * 1e-3, st == S::kDeadlineTruncated,
                                   it->second.message});
          }
        }
        pending.erase(found);
      }
      it = got.erase(it);
    }
  };
  for (long k = 0; k < total; ++k) {
    const auto due = start + phase + period * k;
    // Wait on the reply socket until the send is due, so that a reply is handled when it
    // arrives (a spin or a millisecond-rounded wait would add its own delay to the latency).
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(due - Clock::now()).count();
      if (left <= 0) break;
      client.poll_us(left);
      collect();
    }
    hgp::rollout_request_t request = hgpd::build_request(scenario, ro);
    request.seed = int64_t(index) * 1000003 + k;
    int64_t id = 0;
    const int64_t sent_at = hgpd::monotonic_ns();
    if (!client.send(&request, &id, &error)) {
      ++out->send_failures;
      continue;
    }
    pending[id] = sent_at;
    ++out->sent;
    client.poll(0);
    collect();
  }
  const auto end = Clock::now() + std::chrono::milliseconds(o.grace_ms);
  while (!pending.empty() && Clock::now() < end) {
    client.poll_us(50000);
    collect();
  }
  out->malformed = client.malformed_replies();
  out->duplicates = long(client.replies_decoded()) - out->received;
  for (const auto& [id, sent_ns] : pending) out->lost_sent_ns.push_back(sent_ns);
}

// Nanoseconds per ownership decision (peek the id, rendezvous over the live set), as a
// daemon's receive thread makes it for every request, with `members` in the group.
double time_ownership_decision(int members) {
  const int64_t heard_ns = hgpd::monotonic_ns();
  hgpd::GroupMembership group(1, hgpd::kRequestChannel);
  group.set_model(7);
  group.set_serving(true);
  for (int m = 2; m <= members; ++m) {
    hgpd::PeerStatus s;
    s.daemon_id = int64_t(m) * 0x9e3779b97f4a7c15LL;
    s.model_checksum = 7;
    std::strcpy(s.request_channel, hgpd::kRequestChannel);
    s.status_period_us = 1000000;
    group.on_status(s, heard_ns);
  }
  hgp::rollout_request_t request;
  request.reply_channel = "R";
  request.n_x = request.n_u = request.horizon = request.policy_steps = request.n_u_bounds = 0;
  std::vector<uint8_t> bytes(size_t(request.getEncodedSize()));
  request.encode(bytes.data(), 0, int(bytes.size()));
  const int n = 2000000;
  long owned = 0;
  const int64_t t0 = hgpd::monotonic_ns();
  for (int i = 0; i < n; ++i) {
    hgpd::store_be64(bytes.data() + 16, uint64_t(i));  // the request id
    owned += group.owns_message(bytes.data(), bytes.size(), t0) ? 1 : 0;
  }
  const double ns = double(hgpd::monotonic_ns() - t0) / n;
  if (owned == 0 || owned == n) return NAN;  // the decision did not split the ids
  return ns;
}

const char* kUsage =
    "usage: hgp-bench daemon --model M --scenario S.json [options]\n"
    "  Starts hgpd in a private network namespace (or drives one at --lcm-url) and runs\n"
    "  N open-loop clients at R Hz each; prints end-to-end latency p50/p99/p99.9/max,\n"
    "  deadline misses, degraded/refused/lost counts, daemon CPU time and RSS.\n"
    "  --clients N (4) --rate HZ (20) --duration S (10) --deadline-ms MS (20)\n"
    "  --workers W (2, hgpd --workers) --mc-samples N (0 = daemon default)\n"
    "  --horizon T (0 = scenario's) --grace-ms MS (2000) --pin (daemon on cores\n"
    "  0..W-1, worker i on core i, client i on core n-1-i mod n)\n"
    "  --realtime-priority P (1..47: hgpd --realtime-priority P, the clients at SCHED_FIFO\n"
    "  P + 2; the stall probe runs at 50)\n"
    "  --daemons N (1: hgpd processes sharing the request channel; shares, duplicates)\n"
    "  --kill-at-ms T (0: SIGKILL the first daemon T ms into the run; lost, recovery)\n"
    "  --status-period-ms P (1000, hgpd --status-period: a member is out after 3 P)\n"
    "  --hgpd PATH (default: next to hgp-bench)\n"
    "  --lcm-url URL (connect to a running hgpd; --pid P to sample its CPU/RSS)\n"
    "  --json OUT (one JSON object with every figure)\n";

bool parse(int argc, char** argv, DaemonBenchOptions* o, std::string* error) {
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* s) {
      if (i + 1 >= argc) {
        *error = a + " needs a value";
        return false;
      }
      *s = argv[++i];
      return true;
    };
    auto number = [&](int* v, int lo, int hi) {
      std::string s;
      if (!value(&s)) return false;
      char* end = nullptr;
      const long x = std::strtol(s.c_str(), &end, 10);
      if (!end || *end || x < lo || x > hi) {
        *error = a + " wants an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + s + "'";
        return false;
      }
      *v = int(x);
      return true;
    };
    bool ok = true;
    if (a == "--model") ok = value(&o->model);
    else if (a == "--scenario") ok = value(&o->scenario);
    else if (a == "--lcm-url") ok = value(&o->lcm_url);
    else if (a == "--hgpd") ok = value(&o->hgpd);
    else if (a == "--json") ok = value(&o->json);
    else if (a == "--clients") ok = number(&o->clients, 1, 256);
    else if (a == "--rate") ok = number(&o->rate, 1, 10000);
    else if (a == "--duration") ok = number(&o->duration, 1, 3600);
    else if (a == "--workers") ok = number(&o->workers, 1, 256);
    else if (a == "--deadline-ms") ok = number(&o->deadline_ms, 1, 3600000);
    else if (a == "--mc-samples") ok = number(&o->mc_samples, 0, 1000000);
    else if (a == "--horizon") ok = number(&o->horizon, 0, 100000);
    else if (a == "--grace-ms") ok = number(&o->grace_ms, 0, 600000);
    else if (a == "--pid") ok = number(&o->pid, 1, 1 << 30);
    else if (a == "--realtime-priority") ok = number(&o->realtime_priority, 0, 47);
    else if (a == "--daemons") ok = number(&o->daemons, 1, 16);
    else if (a == "--kill-at-ms") ok = number(&o->kill_at_ms, 0, 3600000);
    else if (a == "--status-period-ms") ok = number(&o->status_period_ms, 10, 3600000);
    else if (a == "--pin") o->pin = true;
    else if (a == "--in-namespace") {
    } else {
      *error = "unknown option '" + a + "'";
      return false;
    }
    if (!ok) return false;
  }
  if (o->scenario.empty()) {
    *error = "--scenario is required";
    return false;
  }
  if (o->daemons > 1 && !o->lcm_url.empty()) {
    *error = "--daemons starts its own group: not with --lcm-url";
    return false;
  }
  if (o->kill_at_ms > 0 && o->daemons < 2) {
    *error = "--kill-at-ms needs --daemons 2 or more (someone must take over)";
    return false;
  }
  if (o->lcm_url.empty() && o->model.empty()) {
    *error = "--model is required unless --lcm-url names a running hgpd";
    return false;
  }
  return true;
}

}  // namespace

int bench_daemon(int argc, char** argv) {
  DaemonBenchOptions o;
  std::string error;
  for (int i = 2; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  if (!parse(argc, argv, &o, &error)) {
    std::fprintf(stderr, "hgp-bench daemon: %s\n", error.c_str());
    return 2;
  }
  const bool start_daemon = o.lcm_url.empty();
  if (!start_daemon && !in_private_netns()) {
    // LCM is multicast: only drive a running daemon from inside a private namespace.
    std::fprintf(stderr, "hgp-bench daemon: --lcm-url needs a private network namespace (only lo); "
                         "run it under unshare --net with the daemon\n");
    return 2;
  }
  if (start_daemon && !in_private_netns()) {
    reexec_in_private_netns(argc, argv, "--in-namespace", &error);
    std::fprintf(stderr, "hgp-bench daemon: %s\n", error.c_str());
    return 1;
  }
  hgp::Scenario scenario;
  if (!hgp::read_scenario(o.scenario, &scenario, &error)) {
    std::fprintf(stderr, "hgp-bench daemon: %s\n", error.c_str());
    return 2;
  }
  const int n_cpu = int(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<pid_t> daemon_pids;
  if (o.pid > 0) daemon_pids.push_back(o.pid);
  std::vector<std::string> log_paths;
  std::vector<int64_t> daemon_ids;  // from each log's "daemon id" line
  std::string cost_model_line;  // from hgpd's log when the bench starts it
  auto stop_daemons = [&]() {
    if (!start_daemon) return;
    for (pid_t p : daemon_pids) kill(p, SIGTERM);
    for (pid_t p : daemon_pids) {
      int status = 0;
      waitpid(p, &status, 0);
    }
    for (const std::string& path : log_paths) unlink(path.c_str());
  };
  if (start_daemon) {
    o.lcm_url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
    if (o.hgpd.empty()) o.hgpd = hgpd_beside_self();
    const std::string workers = std::to_string(o.workers);
    const std::string deadline = std::to_string(o.deadline_ms);
    const std::string priority = std::to_string(o.realtime_priority);
    char period[32];
    std::snprintf(period, sizeof(period), "%g", o.status_period_ms / 1000.0);
    for (int d = 0; d < o.daemons; ++d) {
      char log_path[] = "/tmp/hgp-bench-hgpd-XXXXXX";
      const int log_fd = mkstemp(log_path);
      if (log_fd < 0) {
        std::fprintf(stderr, "hgp-bench daemon: cannot make a log file\n");
        stop_daemons();
        return 1;
      }
      log_paths.push_back(log_path);
      const pid_t pid = fork();
      if (pid == 0) {
        if (o.pin) {
          cpu_set_t set;
          CPU_ZERO(&set);
          for (int w = 0; w < o.workers; ++w) CPU_SET(w % n_cpu, &set);
          sched_setaffinity(0, sizeof(set), &set);
        }
        dup2(log_fd, 2);
        std::vector<const char*> args = {o.hgpd.c_str(), "--model", o.model.c_str(), "--lcm-url", o.lcm_url.c_str(),
                                         "--workers", workers.c_str(), "--deadline-ms", deadline.c_str(),
                                         "--status-period", period};
        if (o.pin) args.push_back("--pin-workers");
        if (o.realtime_priority > 0) {
          args.push_back("--realtime-priority");
          args.push_back(priority.c_str());
        }
        args.push_back(nullptr);
        execv(o.hgpd.c_str(), const_cast<char* const*>(args.data()));
        std::fprintf(stderr, "exec %s failed\n", o.hgpd.c_str());
        _exit(127);
      }
      close(log_fd);
      daemon_pids.push_back(pid);
      // Wait up to 60 s for "serving on" in the daemon's log (model load included); one
      // daemon at a time, so each joins a group that is already serving.
      bool ready = false;
      for (int i = 0; i < 1200 && !ready; ++i) {
        std::ifstream f(log_paths.back());
        std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        ready = text.find("serving on") != std::string::npos;
        // hgpd's calibration, for the report: every admission decision starts from it.
        const size_t at = text.find("cost model: ");
        if (ready && at != std::string::npos && cost_model_line.empty())
          cost_model_line = text.substr(at, text.find('\n', at) - at);
        const size_t id_at = text.find("daemon id ");
        if (ready && id_at != std::string::npos)
          daemon_ids.push_back(int64_t(std::strtoull(text.c_str() + id_at + 10, nullptr, 16)));
        int status = 0;
        if (!ready && waitpid(pid, &status, WNOHANG) == pid) {
          std::fprintf(stderr, "hgp-bench daemon: hgpd exited early:\n%s", text.c_str());
          daemon_pids.pop_back();
          stop_daemons();
          return 1;
        }
        if (!ready) usleep(50000);
      }
      if (!ready) {
        std::fprintf(stderr, "hgp-bench daemon: hgpd did not start (log %s)\n", log_paths.back().c_str());
        stop_daemons();
        return 1;
      }
    }
  }
  auto sample_daemons = [&]() {
    std::vector<ProcSample> v;
    for (pid_t p : daemon_pids) v.push_back(sample_process(p));
    return v;
  };
  // Warm-up: one request per client slot, not counted.
  {
    hgpd::RolloutClient warm;
    if (warm.open(o.lcm_url, o.lcm_url, &error)) {
      hgpd::RequestOptions ro;
      ro.mc_samples = o.mc_samples;
      ro.horizon = o.horizon;
      ro.deadline_us = 2000000;
      for (int i = 0; i < 3; ++i) {
        hgp::rollout_request_t request = hgpd::build_request(scenario, ro);
        hgpd::RolloutResponse response;
        if (!warm.call(&request, 5000, &response, &error)) {
          std::fprintf(stderr, "hgp-bench daemon: warm-up request: %s\n", error.c_str());
          stop_daemons();
          return 1;
        }
      }
    }
  }
  const std::vector<ProcSample> befores = sample_daemons();
  const ProcSample clients_before = sample_process(getpid());
  std::vector<ClientResult> results(o.clients);
  std::vector<std::thread> threads;
  const auto start = Clock::now() + std::chrono::milliseconds(200);
  StallProbe probe;
  probe.start();
  for (int c = 0; c < o.clients; ++c)
    threads.emplace_back(run_client, std::cref(o), std::cref(scenario), c, start, &results[c]);
  int64_t kill_ns = 0;
  if (o.kill_at_ms > 0 && start_daemon) {
    std::this_thread::sleep_until(start + std::chrono::milliseconds(o.kill_at_ms));
    kill_ns = hgpd::monotonic_ns();
    kill(daemon_pids[0], SIGKILL);
  }
  for (auto& t : threads) t.join();
  probe.stop();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const std::vector<ProcSample> afters = sample_daemons();
  // Summed over the daemons alive at both ends (a killed one has no figure after).
  ProcSample before, after;
  for (size_t d = 0; d < afters.size(); ++d) {
    if (afters[d].cpu_s < 0 || befores[d].cpu_s < 0) continue;
    before.cpu_s = std::max(0.0, before.cpu_s) + befores[d].cpu_s;
    after.cpu_s = std::max(0.0, after.cpu_s) + afters[d].cpu_s;
    before.rss_kb = std::max(0L, before.rss_kb) + befores[d].rss_kb;
    after.rss_kb = std::max(0L, after.rss_kb) + afters[d].rss_kb;
    after.hwm_kb = std::max(0L, after.hwm_kb) + afters[d].hwm_kb;
  }
  const ProcSample clients_after = sample_process(getpid());
  if (start_daemon) {
    if (kill_ns > 0) {
      int status = 0;
      waitpid(daemon_pids[0], &status, 0);
      daemon_pids.erase(daemon_pids.begin());
    }
    stop_daemons();
  }

  ClientResult total;
  for (const ClientResult& r : results) {
    if (!r.error.empty()) {
      std::fprintf(stderr, "hgp-bench daemon: client: %s\n", r.error.c_str());
      return 1;
    }
    total.latency_ms.insert(total.latency_ms.end(), r.latency_ms.begin(), r.latency_ms.end());
    total.refusal_latency_ms.insert(total.refusal_latency_ms.end(), r.refusal_latency_ms.begin(),
                                    r.refusal_latency_ms.end());
    total.outside_ms.insert(total.outside_ms.end(), r.outside_ms.begin(), r.outside_ms.end());
    total.misses.insert(total.misses.end(), r.misses.begin(), r.misses.end());
    for (const auto& [rung, count] : r.rungs) total.rungs[rung] += count;
    total.sent += r.sent;
    total.received += r.received;
    total.ok += r.ok;
    total.degraded += r.degraded;
    total.truncated += r.truncated;
    total.refused += r.refused;
    total.errors += r.errors;
    total.late += r.late;
    total.paced += r.paced;
    total.paced_from.insert(total.paced_from.end(), r.paced_from.begin(), r.paced_from.end());
    total.malformed += r.malformed;
    total.send_failures += r.send_failures;
    total.unknown_ids += r.unknown_ids;
    total.duplicates += r.duplicates;
    for (const auto& [id, n] : r.share) total.share[id] += n;
    total.lost_sent_ns.insert(total.lost_sent_ns.end(), r.lost_sent_ns.begin(), r.lost_sent_ns.end());
  }
  // Latency percentiles over served replies; refusals (fast by design) apart.
  const double p50 = percentile(total.latency_ms, 0.5), p99 = percentile(total.latency_ms, 0.99),
               p999 = percentile(total.latency_ms, 0.999), pmax = percentile(total.latency_ms, 1.0);
  const long lost = total.sent - total.received;
  const double cpu = before.cpu_s >= 0 && after.cpu_s >= 0 ? after.cpu_s - before.cpu_s : NAN;
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 0) load[0] = NAN;
  const std::string realtime =
      o.realtime_priority > 0 ? ", SCHED_FIFO " + std::to_string(o.realtime_priority) : std::string();
  std::printf("daemon bench: %d clients x %d Hz for %d s, deadline %d ms, %d workers%s%s, %s%s\n", o.clients,
              o.rate, o.duration, o.deadline_ms, o.workers, o.pin ? ", pinned" : "", realtime.c_str(),
              o.daemons > 1 ? (std::to_string(o.daemons) + " hgpd ").c_str() : "hgpd ",
              start_daemon ? "started in a private netns" : o.lcm_url.c_str());
  if (!cost_model_line.empty()) std::printf("hgpd %s\n", cost_model_line.c_str());
  // The group: shares, duplicates, and what a kill cost.
  long lost_after_kill = 0;
  double recovery_ms = NAN;
  if (kill_ns > 0)
    for (int64_t sent_ns : total.lost_sent_ns)
      if (sent_ns >= kill_ns) {
        ++lost_after_kill;
        const double ms = double(sent_ns - kill_ns) * 1e-6;
        recovery_ms = std::isnan(recovery_ms) ? ms : std::max(recovery_ms, ms);
      }
  const double decision_ns = time_ownership_decision(o.daemons > 1 ? o.daemons : 3);
  const double decision16_ns = time_ownership_decision(16);
  std::string shares;
  for (size_t d = 0; d < daemon_ids.size(); ++d) {
    const auto found = total.share.find(daemon_ids[d]);
    shares += (d ? ", " : "") + std::string("#") + std::to_string(d) + " " + hgpd::format_daemon_id(daemon_ids[d]) +
              ": " + std::to_string(found == total.share.end() ? 0 : found->second);
  }
  if (o.daemons > 1) {
    std::printf("group: %d daemons, status period %d ms (a member is out after %d ms); replies by daemon: %s; "
                "duplicates %ld\n", o.daemons, o.status_period_ms, 3 * o.status_period_ms, shares.c_str(),
                total.duplicates);
    if (kill_ns > 0) {
      std::printf("kill: #0 SIGKILLed %d ms into the run; lost after it %ld, before it %ld; ", o.kill_at_ms,
                  lost_after_kill, long(total.lost_sent_ns.size()) - lost_after_kill);
      if (lost_after_kill > 0)
        std::printf("recovery: the last lost request was sent %.0f ms after the kill (%.2f status periods)\n",
                    recovery_ms, recovery_ms / o.status_period_ms);
      else
        std::printf("recovery: nothing was lost\n");
    }
  }
  std::printf("group logic per request (in-process: peek the id, rendezvous over the live set): %.1f ns with %d "
              "members, %.1f ns with 16\n", decision_ns, o.daemons > 1 ? o.daemons : 3, decision16_ns);
  std::printf("requests: sent %ld, replies %ld (ok %ld, degraded %ld, truncated %ld, refused %ld, errors %ld), "
              "lost %ld, send failures %ld, malformed %ld, unknown ids %ld\n",
              total.sent, total.received, total.ok, total.degraded, total.truncated, total.refused, total.errors,
              lost, total.send_failures, total.malformed, total.unknown_ids);
  std::printf("latency ms (served): p50 %.2f, p99 %.2f, p99.9 %.2f, max %.2f; deadline misses %ld\n", p50, p99,
              p999, pmax, total.late);
  const double outside_p50 = percentile(total.outside_ms, 0.5), outside_p99 = percentile(total.outside_ms, 0.99),
               outside_max = percentile(total.outside_ms, 1.0);
  if (!total.outside_ms.empty())
    std::printf("outside hgpd's queue + compute (transit, receipt, encode, publish, decode) ms: "
                "p50 %.2f, p99 %.2f, max %.2f\n", outside_p50, outside_p99, outside_max);
  std::sort(total.misses.begin(), total.misses.end(),
            [](const Miss& a, const Miss& b) { return a.latency_ms > b.latency_ms; });
  long misses_in_stalls = 0;
  for (const Miss& m : total.misses) misses_in_stalls += probe.overlaps(m.sent_ns, m.arrived_ns) ? 1 : 0;
  std::printf("machine stalls (%s probe thread per CPU, 1 ms wake-ups): %zu over 2 ms, longest %.2f ms; "
              "deadline misses during one: %ld of %ld\n",
              probe.realtime() ? "SCHED_FIFO" : "normal-priority", probe.stalls().size(), probe.max_ms(),
              misses_in_stalls, total.late);
  // On a shared virtual machine the host sometimes deschedules the vCPUs for tens of ms,
  // many times a second: then the run measures the host.
  if (probe.stalls().size() > size_t(2 * wall) || probe.max_ms() > 50)
    std::printf("warning: the machine itself stalled %zu times (longest %.0f ms) in %.0f s: these figures "
                "measure the host more than hgpd; rerun when `hgp-bench daemon` reports few stalls\n",
                probe.stalls().size(), probe.max_ms(), wall);
  for (size_t i = 0; i < total.misses.size() && i < 5; ++i) {
    const Miss& m = total.misses[i];
    std::printf("  miss: %.2f ms = queue %.2f + compute %.2f + outside %.2f%s%s\n    hgpd: %s\n", m.latency_ms,
                m.queue_ms, m.compute_ms, m.latency_ms - m.queue_ms - m.compute_ms,
                m.truncated ? " (truncated)" : "",
                probe.overlaps(m.sent_ns, m.arrived_ns) ? " during a machine stall" : "",
                m.message.empty() ? "-" : m.message.c_str());
  }
  const double refusal_p99 = percentile(total.refusal_latency_ms, 0.99);
  if (!total.refusal_latency_ms.empty())
    std::printf("refusals: p99 %.2f ms\n", refusal_p99);
  std::string rungs_text, rungs_json;
  for (const auto& [rung, count] : total.rungs) {
    rungs_text += (rungs_text.empty() ? "" : "; ") + rung + ": " + std::to_string(count);
    rungs_json += std::string(rungs_json.empty() ? "" : ",") + "\"" + rung + "\":" + std::to_string(count);
  }
  std::printf("served with: %s; paced mid-rollout: %ld", rungs_text.empty() ? "-" : rungs_text.c_str(),
              total.paced);
  const double paced_p50 = percentile(total.paced_from, 0.5);
  if (total.paced > 0)
    std::printf(" (from step p10 %.0f, p50 %.0f, p90 %.0f)", percentile(total.paced_from, 0.1), paced_p50,
                percentile(total.paced_from, 0.9));
  std::printf("\n");
  std::printf("hgpd: CPU %.2f s over %.2f s wall (%.0f%% of one core), RSS %ld -> %ld kB, peak %ld kB; "
              "load average %.2f\n",
              cpu, wall, 100 * cpu / wall, before.rss_kb, after.rss_kb, after.hwm_kb, load[0]);
  // The clients share the cores with hgpd: each one's LCM receive thread reads every
  // datagram on the group (all requests and all replies), not only its own replies.
  const double clients_cpu = clients_after.cpu_s - clients_before.cpu_s;
  std::printf("clients (this process, incl. LCM receive threads): CPU %.2f s (%.0f%% of one core)\n", clients_cpu,
              100 * clients_cpu / wall);
  if (!o.json.empty()) {
    // Formatted into memory, then written through the one output-file path.
    char* text = nullptr;
    size_t text_bytes = 0;
    FILE* f = open_memstream(&text, &text_bytes);
    if (f) {
      std::fprintf(f,
                   "{\"clients\":%d,\"rate_hz\":%d,\"duration_s\":%d,\"deadline_ms\":%d,\"workers\":%d,\"pinned\":%s,"
                   "\"realtime_priority\":%d,"
                   "\"sent\":%ld,\"replies\":%ld,\"ok\":%ld,\"degraded\":%ld,\"truncated\":%ld,\"refused\":%ld,"
                   "\"errors\":%ld,\"lost\":%ld,\"deadline_misses\":%ld,\"p50_ms\":%s,\"p99_ms\":%s,"
                   "\"p999_ms\":%s,\"max_ms\":%s,\"daemon_cpu_s\":%.3f,\"wall_s\":%.3f,\"rss_before_kb\":%ld,"
                   "\"rss_after_kb\":%ld,\"rss_peak_kb\":%ld,\"load1\":%.2f,\"refusal_p99_ms\":%s,"
                   "\"daemons\":%d,\"duplicates\":%ld,\"lost_after_kill\":%ld,\"recovery_ms\":%s,\"group_decision_ns\":%s,"
                   "\"machine_stalls\":%zu,\"longest_stall_ms\":%.3f,\"misses_during_stalls\":%ld,\"outside_p50_ms\":%s,\"outside_p99_ms\":%s,\"outside_max_ms\":%s,\"paced\":%ld,\"paced_from_p50\":%s,\"clients_cpu_s\":%.3f,\"served_with\":{%s}}\n",
                   o.clients, o.rate, o.duration, o.deadline_ms, o.workers, o.pin ? "true" : "false", o.realtime_priority, total.sent,
                   total.received, total.ok, total.degraded, total.truncated, total.refused, total.errors, lost,
                   total.late, json_number(p50).c_str(), json_number(p99).c_str(), json_number(p999).c_str(),
                   json_number(pmax).c_str(), cpu, wall, before.rss_kb, after.rss_kb, after.hwm_kb, load[0],
                   json_number(refusal_p99).c_str(), o.daemons, total.duplicates, lost_after_kill,
                   json_number(recovery_ms).c_str(), json_number(decision_ns).c_str(), probe.stalls().size(), probe.max_ms(), misses_in_stalls,
                   json_number(outside_p50).c_str(),
                   json_number(outside_p99).c_str(), json_number(outside_max).c_str(), total.paced,
                   json_number(paced_p50).c_str(),
                   clients_cpu, rungs_json.c_str());
      std::fclose(f);
      std::string error;
      const bool written = hgp::write_output_file(o.json, text, text_bytes, &error);
      std::free(text);
      if (!written) {
        std::fprintf(stderr, "hgp-bench: %s\n", error.c_str());
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace hgp_bench
