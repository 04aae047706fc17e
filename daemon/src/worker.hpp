// worker.hpp - serves one queued request at a time: decodes it into memory sized at
// start, checks its values, decides admission, runs the rollout (or a batch request's
// candidates, one after another) in this worker's own workspace, encodes the reply into
// this worker's buffer and publishes it. After
// construction nothing here allocates (tests count it).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "batch_values.hpp"
#include "daemon_stats.hpp"
#include "model_holder.hpp"
#include "reply_sink.hpp"
#include "request_queue.hpp"
#include "request_values.hpp"

namespace hgpd {

struct WorkerOptions {
  int index = 0;                 // which of the serving model's workspaces is ours
  int64_t default_deadline_us = 1000000;
  int min_mc_samples = 32;
  int64_t delivery_margin_us = 1000;  // kept free after publishing: transit and the client's decode
  int batch_helpers = 0;         // idle workers a batch may call on (queued helper slots)
};

// A batch being served, shared with the workers that help: candidates are claimed one at
// a time from `next`; each is computed into the serving worker's arrays by whoever claimed
// it (in its own workspace), with the same rung and seed, so the result does not depend on
// who computed what.
struct BatchShare {
  std::mutex mutex;
  std::condition_variable idle;
  uint64_t generation = 0;  // a helper slot of another generation is stale
  bool open = false;        // helpers may still join
  int active = 0;           // helpers computing
  int joined = 0;           // helpers that came while the batch was open
  int next = 0;             // next candidate to claim (under mutex)
  std::shared_ptr<ServingModel> model;
  const hgp_batch_request* request = nullptr;
  const class BatchValues* values = nullptr;
  bool moments = false;
  hgp_cost_summary* costs = nullptr;
  hgp_moments* moment_outputs = nullptr;
  hgp_batch_stats* stats = nullptr;
  hgp_status* status = nullptr;  // (candidates)
};

class Worker {
 public:
  // Sized for `limits` (n_x and n_u stay fixed for the daemon's life: a reload to other
  // dimensions is refused).
  Worker(const WorkerOptions& options, const RequestLimits& limits, const ModelHolder* models,
         ReplySink* sink, DaemonStats* stats);

  // Answers the request in `slot` (exactly one reply is published).
  void serve(const RequestSlot& slot);

  // Pops and serves until the queue is closed and drained.
  void run(RequestQueue* queue);

 private:
  void serve_batch(const RequestSlot& slot, const std::shared_ptr<ServingModel>& model, int64_t start_ns,
                   int64_t queue_us);
  // Computes candidates of `share` until none is left; true if it computed any.
  void compute_candidates(BatchShare& share);
  void help(BatchShare* share, uint64_t generation);
  void reply_batch(const RequestSlot& slot, const ServingModel& model, ResponseStatus status,
                   const char* message, int32_t answered, int64_t queue_us, int64_t compute_us,
                   const hgp_rung& rung);
  void reply(const RequestSlot& slot, const ServingModel& model, ResponseStatus status,
             const char* message, const hgp_rollout_result* result, int64_t queue_us,
             int64_t compute_us, int mc_samples, int components,
             const hgp_rollout_stats* rollout_stats = nullptr);

  WorkerOptions options_;
  RequestLimits limits_;
  const ModelHolder* models_;
  ReplySink* sink_;
  DaemonStats* stats_;
  RequestValues values_;
  BatchValues batch_values_;
  // A batch's per-candidate outputs, sized at start: costs for kMaxCandidates, moments for
  // as many candidates as the largest reply holds.
  std::vector<double> cost_memory_, moment_memory_;
  std::vector<hgp_cost_summary> costs_;
  std::vector<hgp_moments> moments_;
  std::vector<hgp_batch_stats> batch_stats_;
  std::vector<hgp_status> batch_status_;
  std::vector<double> gains_;       // a candidate's gain per step (BatchValues::candidate)
  BatchShare share_;
  RequestQueue* queue_ = nullptr;   // set by run(): where helper slots go
  std::vector<uint8_t> reply_buffer_;
  int64_t deadline_ns_ = 0;  // of the request being served
  int64_t received_ns_ = 0;
};

// Publishes a reply without a mixture (bad request, overloaded, ...) from any thread;
// uses a stack buffer. `model` may be NULL. A batch request's refusal is a
// rollout_batch_response_t with no candidates.
void send_refusal(ReplySink* sink, DaemonStats* stats, const char* channel, int64_t request_id,
                  ResponseStatus status, const char* message, const ServingModel* model,
                  int64_t received_ns, bool batch = false);

}  // namespace hgpd
