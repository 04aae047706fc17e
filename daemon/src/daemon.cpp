#include "daemon.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <vector>

#include "clock.hpp"
#include "printable_text.hpp"
#include "status_report.hpp"
#include "thread_placement.hpp"

namespace hgpd {
namespace {

sigset_t daemon_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  return set;
}

ServingLimits serving_limits(const DaemonOptions& o) {
  ServingLimits l;
  l.max_horizon = o.max_horizon;
  l.max_components = o.max_components;
  l.mc_samples = o.mc_samples;
  l.workers = o.workers;
  return l;
}

void log_line(const std::string& line) { std::fprintf(stderr, "hgpd: %s\n", line.c_str()); }

// Complete request messages from the UDP receive path into the intake, the ones this
// daemon owns in its group; the group's statuses into the membership.
class IntakeHandler : public UdpmReceiver::Handler {
 public:
  IntakeHandler(RequestIntake* intake, GroupMembership* group, DaemonStats* stats,
                std::atomic<bool>* announce_now, std::atomic<bool>* leave_heard, bool quiet)
      : intake_(intake), group_(group), stats_(stats), announce_now_(announce_now),
        leave_heard_(leave_heard), quiet_(quiet) {}
  void on_message(const uint8_t* data, size_t size, int64_t arrival_ns) override {
    if (!group_->owns_message(data, size, monotonic_ns())) return drop();
    intake_->on_message(data, size, arrival_ns);
  }
  void on_oversized(const uint8_t* start, size_t start_size, size_t message_bytes,
                    int64_t arrival_ns) override {
    if (!group_->owns_message(start, start_size, monotonic_ns())) return drop();
    intake_->on_oversized(start, start_size, message_bytes, arrival_ns);
  }
  void on_side_message(const uint8_t* data, size_t size, int64_t) override {
    PeerStatus status;
    const char* why = "";
    if (!read_status(data, size, &status, &why)) {
      if (stats_->statuses_ignored.fetch_add(1) == 0)
        log_line(std::string("group: a status message that is not this version's was ignored "
                             "(") + why + "); such messages are counted in statuses_ignored");
      return;
    }
    const int64_t now = monotonic_ns();
    const GroupMembership::Event e = group_->on_status(status, now);
    using Event = GroupMembership::Event;
    if (e.kind == Event::kJoiningPeer) *announce_now_ = true;
    if (e.kind == Event::kSelfLeaving) *leave_heard_ = true;
    if (e.kind == Event::kJoined && !e.same_model) {
      char line[320];
      std::snprintf(line, sizeof(line),
                    "warning: group: daemon %s on this request channel serves another model "
                    "(crc32 %08llx): both models answer each request; give each model its own "
                    "--request-channel",
                    format_daemon_id(e.id).c_str(), static_cast<unsigned long long>(e.checksum));
      log_line(line);
    } else if (e.kind == Event::kJoined && !quiet_) {
      log_line("group: daemon " + format_daemon_id(e.id) + " joined; members serving this model: " +
               std::to_string(group_->group_size(now)));
    } else if (e.kind == Event::kLeft && !quiet_) {
      log_line("group: daemon " + format_daemon_id(e.id) + " left; members serving this model: " +
               std::to_string(group_->group_size(now)));
    } else if (e.kind == Event::kFull && !full_reported_) {
      full_reported_ = true;
      log_line("warning: group: more than " + std::to_string(GroupMembership::kMaxPeers) +
               " daemons on this request channel; the others are ignored");
    }
  }

 private:
  void drop() {
    stats_->received.fetch_add(1);
    stats_->not_owner.fetch_add(1);
  }
  RequestIntake* intake_;
  GroupMembership* group_;
  DaemonStats* stats_;
  std::atomic<bool>* announce_now_;
  std::atomic<bool>* leave_heard_;
  bool quiet_;
  bool full_reported_ = false;
};

}  // namespace

void block_daemon_signals() {
  const sigset_t set = daemon_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

Daemon::Daemon(const DaemonOptions& options) : options_(options) {
  stats_.daemon_id = new_daemon_id();
  group_.reset(new GroupMembership(stats_.daemon_id, options_.request_channel));
}

Daemon::~Daemon() { shutdown(); }

void Daemon::log(const std::string& line) const { log_line(line); }

bool Daemon::start(std::string* error) {
  start_ns_ = monotonic_ns();
  UdpmUrl url, reply_url;
  if (!parse_udpm_url(options_.lcm_url, &url, error) ||
      !parse_udpm_url(options_.reply_lcm_url, &reply_url, error))
    return false;
  if (url.ttl != 0 || reply_url.ttl != 0)
    log("warning: LCM URL without ttl=0: traffic may leave this host");

  // Loaded on its own thread while this one keeps taking signals: a SIGTERM during a long
  // load or calibration stops it (the calibration gives up between rollouts).
  LoadControl control;
  control.cancel = &cancel_load_;
  start_load(control);
  while (!load_done_.load()) {
    const int signal = wait_for_signal(50 * 1000000);
    if (signal == SIGINT || signal == SIGTERM) {
      log(std::string(signal_name(signal)) + " during start-up: stopping");
      cancel_load_ = true;
      finish_load();
      stopped_by_signal_ = true;
      *error = std::string("stopped by ") + signal_name(signal) + " before serving";
      return false;
    }
    if (signal == SIGHUP) log("SIGHUP during start-up: ignored (the model is being loaded)");
  }
  std::shared_ptr<ServingModel> model = finish_load();
  if (!model) {
    *error = load_error_;
    return false;
  }
  models_.set(model);
  group_->set_model(int64_t(model->info().checksum));
  const RequestLimits& limits = model->request_limits();
  const hgp_model_info& info = model->info();
  const size_t request_bytes = max_queued_request_bytes(limits);  // batch requests too
  const size_t reply_bytes =
      max_response_bytes(limits.n_x, limits.max_horizon, limits.max_components);
  if (!options_.quiet) {
    char line[512];
    std::snprintf(line, sizeof(line),
                  "model %s (%s): n_x %d, n_u %d, %d modes, %d transitions, crc32 %08x; "
                  "limits: horizon %d, components %d, mc_samples %d; %d workers x %zu B "
                  "workspace; queue %d x %zu B; largest reply %zu B",
                  hgp::printable_text(info.name).c_str(), options_.model_path.c_str(), info.n_x,
                  info.n_u, info.n_modes, info.n_transitions, info.checksum, limits.max_horizon,
                  limits.max_components, limits.max_mc_samples, options_.workers, model->workspace_bytes(),
                  options_.queue_capacity, request_bytes, reply_bytes);
    log(line);
    log(describe_cost_model(model->cost()));
  }
  log("daemon id " + format_daemon_id(stats_.daemon_id));

  queue_.reset(new RequestQueue(options_.queue_capacity, request_bytes));
  lcm_ = lcm_create(options_.lcm_url.c_str());
  if (!lcm_) {
    *error = "cannot open LCM at " + options_.lcm_url;
    return false;
  }
  reply_lcm_ = lcm_;
  if (options_.reply_lcm_url != options_.lcm_url) {
    reply_lcm_ = lcm_create(options_.reply_lcm_url.c_str());
    if (!reply_lcm_) {
      *error = "cannot open LCM at " + options_.reply_lcm_url;
      return false;
    }
  }
  sink_.reset(new LcmReplySink(reply_lcm_));
  intake_.reset(new RequestIntake(&models_, queue_.get(), sink_.get(), &stats_));
  intake_->set_own_channels(options_.request_channel, options_.status_channel);

  WorkerOptions worker_options;
  worker_options.default_deadline_us = int64_t(options_.deadline_ms) * 1000;
  worker_options.min_mc_samples = options_.min_mc_samples;
  worker_options.delivery_margin_us = int64_t(options_.delivery_margin_ms * 1000);
  worker_options.batch_helpers = options_.workers - 1;  // a batch's candidates spread over the workers
  for (int i = 0; i < options_.workers; ++i) {
    worker_options.index = i;
    workers_.emplace_back(new Worker(worker_options, limits, &models_, sink_.get(), &stats_));
  }
  // The CPUs this process may use, in order, for --pin-workers.
  std::vector<int> cpus;
  cpu_set_t allowed;
  if (options_.pin_workers && sched_getaffinity(0, sizeof(allowed), &allowed) == 0)
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  started_ = true;  // from here on shutdown() has threads to join
  for (size_t i = 0; i < workers_.size(); ++i) {
    Worker* w = workers_[i].get();
    RequestQueue* q = queue_.get();
    worker_threads_.emplace_back([w, q] { w->run(q); });
    const pthread_t thread = worker_threads_.back().native_handle();
    if (!cpus.empty() && !pin_thread(thread, cpus[i % cpus.size()], error)) return false;
    if (options_.realtime_priority > 0 && !make_realtime(thread, options_.realtime_priority, error))
      return false;
  }
  if (!cpus.empty() && !options_.quiet) {
    std::string line = "workers pinned to CPUs";
    for (size_t i = 0; i < workers_.size(); ++i) line += " " + std::to_string(cpus[i % cpus.size()]);
    log(line);
  }

  // Requests come through our own checked UDP receive path, never through LCM's receive
  // thread (LCM 1.3.1 can be crashed by a crafted LC03 pair; daemon/README.md). lcm_ only
  // publishes, so LCM never opens a receive socket in hgpd.
  receiver_.reset(new UdpmReceiver(options_.request_channel.c_str(), request_bytes,
                                   options_.status_channel.c_str()));
  if (!receiver_->open(url, error)) {
    *error = options_.lcm_url + ": " + *error;
    return false;
  }
  receive_handler_.reset(new IntakeHandler(intake_.get(), group_.get(), &stats_, &announce_now_,
                                           &leave_heard_, options_.quiet));
  receiving_ = true;
  receive_thread_ = std::thread([this] { receiver_->run(receiving_, receive_handler_.get()); });
  // One above the workers: a request is queued (and a worker woken) at once, not after
  // the rollout that holds the core.
  if (options_.realtime_priority > 0 &&
      !make_realtime(receive_thread_.native_handle(), options_.realtime_priority + 1, error))
    return false;
  if (options_.realtime_priority > 0 && !options_.quiet)
    log("workers at SCHED_FIFO priority " + std::to_string(options_.realtime_priority) +
        ", the receive thread at " + std::to_string(options_.realtime_priority + 1));
  // "serving on" only once multicast reaches the socket (a probe to ourselves; up to 2 s).
  for (int i = 0; i < 400 && !receiver_->hearing(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!receiver_->hearing())
    log("warning: no multicast loopback on " + options_.lcm_url + " after 2 s (is there a "
        "route for 224.0.0.0/4?); serving anyway");

  // What the kernel granted LCM's receive socket (it caps SO_RCVBUF at rmem_max).
  recv_buf_requested_ = url.recv_buf_size;
  recv_buf_granted_ = granted_recv_buffer(url);
  // On one URL the daemon hears its own replies too: a burst is a request plus one
  // largest reply per worker.
  const bool shared_url = reply_url.port == url.port && reply_url.group == url.group;
  const int64_t needed = recv_buffer_needed(
      int64_t(request_bytes) + (shared_url ? int64_t(options_.workers) * int64_t(reply_bytes) : 0));
  char line[384];
  std::snprintf(line, sizeof(line),
                "LCM %s: receive buffer requested %lld B, kernel granted %lld B "
                "(net.core.rmem_max %lld), needed about %lld B",
                options_.lcm_url.c_str(), static_cast<long long>(recv_buf_requested_),
                static_cast<long long>(recv_buf_granted_),
                static_cast<long long>(kernel_rmem_max()), static_cast<long long>(needed));
  if (!options_.quiet || recv_buf_granted_ < needed) log(line);
  if (recv_buf_granted_ >= 0 && recv_buf_granted_ < needed)
    log("warning: receive buffer too small, large messages will be lost: add "
        "recv_buf_size=4194304 to the URL and raise net.core.rmem_max to at least that");
  // Learn the group before owning a share: announce as joining (members answer at once
  // with their statuses), listen, then announce serving; the receive thread starts owning
  // when it hears that announcement, where the members hear it (daemon/README.md).
  announce(Membership::kJoining);
  const double window_s = options_.status_period_s < 0.2 ? options_.status_period_s : 0.2;
  std::this_thread::sleep_for(std::chrono::microseconds(int64_t(window_s * 1e6)));
  announce(Membership::kServing);
  for (int i = 0; i < 400 && !group_->serving(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!group_->serving()) {
    log("warning: did not hear its own status within 2 s; serving without knowing the group");
    group_->set_serving(true);
  }
  if (!options_.quiet)
    log("serving on " + options_.request_channel + " as daemon " +
        format_daemon_id(stats_.daemon_id) + "; members serving this model: " +
        std::to_string(group_->group_size(monotonic_ns())));
  return true;
}

void Daemon::start_load(const LoadControl& control) {
  cancel_load_ = false;
  load_done_ = false;
  load_result_.reset();
  load_error_.clear();
  load_thread_ = std::thread([this, control] {
    load_result_ = ServingModel::load(options_.model_path, serving_limits(options_), control,
                                      &load_error_);
    load_done_ = true;
  });
}

std::shared_ptr<ServingModel> Daemon::finish_load() {
  if (load_thread_.joinable()) load_thread_.join();
  std::shared_ptr<ServingModel> result = std::move(load_result_);
  load_result_.reset();
  return result;
}

bool Daemon::apply_reload(std::shared_ptr<ServingModel> next, const std::string& error) {
  const std::shared_ptr<ServingModel> current = models_.get();
  if (!next) {
    stats_.model_reload_failures.fetch_add(1);
    log("reload refused, still serving " + hgp::printable_text(current->info().name) + ": " +
        error);
    return false;
  }
  models_.set(next);
  group_->set_model(int64_t(next->info().checksum));
  stats_.model_reloads.fetch_add(1);
  char line[256];
  std::snprintf(line, sizeof(line), "reloaded %s: model %s, crc32 %08x",
                options_.model_path.c_str(), hgp::printable_text(next->info().name).c_str(),
                next->info().checksum);
  log(line);
  if (!options_.quiet) log(describe_cost_model(next->cost()));
  return true;
}

LoadControl Daemon::reload_control() {
  const std::shared_ptr<ServingModel> current = models_.get();
  LoadControl control;
  control.cancel = &cancel_load_;
  control.required_n_x = current->info().n_x;
  control.required_n_u = current->info().n_u;
  return control;
}

bool Daemon::reload(std::string* error) {
  std::shared_ptr<ServingModel> next = ServingModel::load(
      options_.model_path, serving_limits(options_), reload_control(), error);
  return apply_reload(next, *error);
}

void Daemon::publish_status(bool take_latency) {
  const std::shared_ptr<ServingModel> model = models_.get();
  StatusContext c;
  c.model = model.get();
  c.uptime_us = (monotonic_ns() - start_ns_) / 1000;
  c.workers = options_.workers;
  c.queue_capacity = queue_ ? queue_->capacity() : 0;
  c.queue_depth = queue_ ? queue_->depth() : 0;
  c.recv_buf_requested = recv_buf_requested_;
  c.recv_buf_granted = recv_buf_granted_;
  c.request_channel = options_.request_channel;
  c.membership = Membership(membership_.load());
  c.status_period_us = int64_t(options_.status_period_s * 1e6);
  c.group_size = group_->group_size(monotonic_ns());
  if (take_latency)
    last_latency_ = stats_.take_latency_period();
  c.latency = &last_latency_;
  const UdpmCounts udp = receive_counts();
  c.extra_counts = {{"udp_malformed", udp.malformed},
                    {"udp_oversized", udp.oversized},
                    {"udp_stray_fragment", udp.stray_fragments},
                    {"udp_evicted", udp.evicted}};
  const std::vector<uint8_t> bytes = encode_status(c, &stats_);
  lcm_publish(lcm_, options_.status_channel.c_str(), bytes.data(), static_cast<unsigned int>(bytes.size()));
}

void Daemon::announce(Membership membership) {
  membership_ = int(membership);
  publish_status(false);
}

void Daemon::expire_members() {
  int64_t gone[8];
  const int n = group_->expire(monotonic_ns(), gone, 8);
  for (int i = 0; i < n && i < 8 && !options_.quiet; ++i)
    log("group: daemon " + format_daemon_id(gone[i]) + " timed out (no status for " +
        std::to_string(GroupMembership::kTimeoutPeriods) + " of its periods); members serving this model: " +
        std::to_string(group_->group_size(monotonic_ns())));
}

int Daemon::wait_for_signal(int64_t timeout_ns) {
  const sigset_t set = daemon_signals();
  const timespec timeout = {time_t(timeout_ns / 1000000000), long(timeout_ns % 1000000000)};
  return sigtimedwait(&set, nullptr, &timeout);
}

const char* Daemon::signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "SIGHUP";
}

// The one signal path: this thread only waits, publishes status and swaps models; a reload
// runs on its own thread, so neither a slow file nor a long calibration holds up status,
// SIGTERM or SIGINT, and the old model serves until the new one is ready.
int Daemon::run_until_signal() {
  const int64_t period_ns = int64_t(options_.status_period_s * 1e9);
  int64_t next_status = monotonic_ns();
  bool reloading = false;
  for (;;) {
    if (reloading && load_done_.load()) {
      reloading = false;
      std::shared_ptr<ServingModel> next = finish_load();
      apply_reload(next, load_error_);
    }
    expire_members();
    const int64_t now = monotonic_ns();
    if (announce_now_.exchange(false) && now < next_status) publish_status(false);
    if (now >= next_status) {
      publish_status();
      next_status += period_ns;
      if (next_status < now) next_status = now + period_ns;
      continue;
    }
    int64_t wait_ns = next_status - now;
    // Short waits: to notice a reload finish, a joining peer's request for our status
    // and members timing out.
    if (wait_ns > 20 * 1000000) wait_ns = 20 * 1000000;
    const int signal = wait_for_signal(wait_ns);
    if (signal == SIGHUP) {
      if (reloading) {
        log("SIGHUP: a reload of " + options_.model_path + " is still running; ignored");
        continue;
      }
      log("SIGHUP: reloading " + options_.model_path);
      start_load(reload_control());
      reloading = true;
    } else if (signal == SIGINT || signal == SIGTERM) {
      log(std::string(signal_name(signal)) + ": draining");
      // Out of the group: the receive thread serves its share up to its own leaving
      // announcement, the members take it from there on (up to 1 s for it to come back).
      const bool has_peers = group_->group_size(monotonic_ns()) > 1;
      announce(Membership::kLeaving);
      for (int i = 0; has_peers && i < 200 && !leave_heard_.load(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (reloading) {
        cancel_load_ = true;
        finish_load();
        log("the reload in progress was abandoned");
      }
      shutdown();
      char line[384];
      std::snprintf(line, sizeof(line), "stopped: %lld received, %lld served, %lld rejected, "
                    "%lld overloaded, %lld dropped, %lld left to other members; udp: %lld datagrams, %lld messages, %lld other "
                    "channels, %lld malformed",
                    static_cast<long long>(stats_.received.load()),
                    static_cast<long long>(stats_.served.load()),
                    static_cast<long long>(stats_.rejected.load()),
                    static_cast<long long>(stats_.overloaded.load()),
                    static_cast<long long>(stats_.dropped_unanswerable.load()),
                    static_cast<long long>(stats_.not_owner.load()),
                    static_cast<long long>(receive_counts().datagrams),
                    static_cast<long long>(receive_counts().messages),
                    static_cast<long long>(receive_counts().other_channel),
                    static_cast<long long>(receive_counts().malformed));
      log(line);
      return 0;
    }
  }
}

void Daemon::shutdown() {
  cancel_load_ = true;
  finish_load();
  receiving_ = false;
  if (receive_thread_.joinable()) receive_thread_.join();
  if (started_) {
    queue_->close();  // workers serve what is queued, then return
    for (std::thread& t : worker_threads_) t.join();
    worker_threads_.clear();
    started_ = false;
  }
  if (reply_lcm_ && reply_lcm_ != lcm_) lcm_destroy(reply_lcm_);
  if (lcm_) lcm_destroy(lcm_);
  lcm_ = reply_lcm_ = nullptr;
}

}  // namespace hgpd
