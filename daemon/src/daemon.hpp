// daemon.hpp - hgpd assembled: the serving model, an LCM receive thread feeding the
// bounded queue through RequestIntake (the requests this daemon owns in its group),
// worker threads, the status publisher and group announcements, reload and drain. The
// signal loop runs on the caller's thread.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm.h>

#include "daemon_options.hpp"
#include "daemon_stats.hpp"
#include "group_membership.hpp"
#include "lcm_reply_sink.hpp"
#include "lcm_url.hpp"
#include "model_holder.hpp"
#include "request_intake.hpp"
#include "request_queue.hpp"
#include "udpm_receiver.hpp"
#include "worker.hpp"

namespace hgpd {

// Blocks SIGINT, SIGTERM and SIGHUP in the calling thread and every thread made after;
// run_until_signal() takes them synchronously. Call before Daemon::start.
void block_daemon_signals();

class Daemon {
 public:
  explicit Daemon(const DaemonOptions& options);
  ~Daemon();

  // Loads and calibrates the model, opens LCM, starts the threads. False with *error.
  bool start(std::string* error);
  // Publishes status every period; SIGHUP reloads (on a thread of its own); returns 0 after
  // SIGINT/SIGTERM and a drain.
  int run_until_signal();
  // Loads options.model_path again and swaps it in; on failure the old model keeps serving.
  bool reload(std::string* error);
  // True when start() failed because SIGINT or SIGTERM came during it.
  bool stopped_by_signal() const { return stopped_by_signal_; }
  // Stops receiving, serves what is queued, joins every thread. Idempotent.
  void shutdown();
  // The periodic status: it takes the latency period.
  void publish_status() { publish_status(true); }

  const DaemonStats& stats() const { return stats_; }
  int64_t daemon_id() const { return stats_.daemon_id; }
  const GroupMembership& group() const { return *group_; }
  int64_t recv_buffer_granted() const { return recv_buf_granted_; }
  // What the request receive path saw (datagrams, drops by kind).
  UdpmCounts receive_counts() const { return receiver_ ? receiver_->counts() : UdpmCounts(); }

 private:
  void log(const std::string& line) const;
  void publish_status(bool take_latency);
  // The status as a member in state `membership` would send it.
  void announce(Membership membership);
  // Logs members that timed out.
  void expire_members();
  static int wait_for_signal(int64_t timeout_ns);  // the signal, or -1 after the timeout
  static const char* signal_name(int signal);
  // A load of options.model_path on load_thread_; finish_load joins it and gives the model
  // (nullptr with load_error_ when it failed).
  void start_load(const LoadControl& control);
  std::shared_ptr<ServingModel> finish_load();
  LoadControl reload_control();
  bool apply_reload(std::shared_ptr<ServingModel> next, const std::string& error);

  DaemonOptions options_;
  DaemonStats stats_;
  std::unique_ptr<GroupMembership> group_;
  std::atomic<int> membership_{int(Membership::kJoining)};
  std::atomic<bool> announce_now_{false};  // a joining peer asked for our status
  std::atomic<bool> leave_heard_{false};   // our own leaving announcement came back
  LatencyPercentiles last_latency_;        // of the last periodic status (main thread)
  ModelHolder models_;
  std::unique_ptr<RequestQueue> queue_;
  lcm_t* lcm_ = nullptr;        // requests and status
  lcm_t* reply_lcm_ = nullptr;  // replies (== lcm_ unless --reply-lcm-url)
  std::unique_ptr<UdpmReceiver> receiver_;  // our own checked receive path (issue 9)
  std::unique_ptr<UdpmReceiver::Handler> receive_handler_;
  std::unique_ptr<LcmReplySink> sink_;
  std::unique_ptr<RequestIntake> intake_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::vector<std::thread> worker_threads_;
  std::thread receive_thread_;
  std::atomic<bool> receiving_{false};
  std::thread load_thread_;
  std::atomic<bool> load_done_{false};
  std::atomic<bool> cancel_load_{false};
  std::shared_ptr<ServingModel> load_result_;  // written by load_thread_, read after the join
  std::string load_error_;
  bool stopped_by_signal_ = false;
  bool started_ = false;
  int64_t start_ns_ = 0;
  int64_t recv_buf_requested_ = 0;
  int64_t recv_buf_granted_ = -1;
};

}  // namespace hgpd
