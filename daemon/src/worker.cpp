#include "worker.hpp"

#include <algorithm>
#include <cstdio>

#include "admission.hpp"
#include "batch_reply_size.hpp"
#include "batch_response.hpp"
#include "clock.hpp"
#include "response_encoder.hpp"

namespace hgpd {
namespace {

ResponseHeader header_for(int64_t request_id, ResponseStatus status, const char* message,
                          const ServingModel* model, DaemonStats* stats) {
  ResponseHeader h;
  h.request_id = request_id;
  h.sequence = stats->next_sequence();
  h.daemon_id = stats->daemon_id;
  h.status = status;
  h.message = message;
  if (model) {
    h.model_checksum = int64_t(model->info().checksum);
    h.model_name = model->info().name;
  }
  return h;
}

void count_and_publish(ReplySink* sink, DaemonStats* stats, const char* channel,
                       const uint8_t* data, size_t size, ResponseStatus status,
                       int64_t received_ns, int64_t deadline_ns) {
  if (size == 0 || !sink->publish(channel, data, size)) stats->publish_failures.fetch_add(1);
  const int64_t now = monotonic_ns();
  if (deadline_ns > 0 && now > deadline_ns &&
      (status == ResponseStatus::kOk || status == ResponseStatus::kDegraded))
    stats->deadline_misses.fetch_add(1);
  stats->count_response(status, (now - received_ns) / 1000);
}

// What admission needs of a single or batch request: the asked-for rung (0 = the limit),
// the model's modes and the learned load.
AdmissionInput admission_input(const RequestView& view, const RequestLimits& limits, int min_mc_samples,
                               const CostTracker& tracker, int64_t now_ns) {
  AdmissionInput in;
  in.horizon = view.horizon;
  in.mc_samples = view.mc_samples > 0 ? view.mc_samples : limits.max_mc_samples;
  in.components = view.max_components > 0 ? view.max_components : limits.max_components;
  in.propagation = view.propagation;
  in.min_mc_samples = min_mc_samples;
  in.n_modes = limits.n_modes;
  in.tracker = &tracker;
  in.now_ns = now_ns;
  return in;
}

}  // namespace

void send_refusal(ReplySink* sink, DaemonStats* stats, const char* channel, int64_t request_id,
                  ResponseStatus status, const char* message, const ServingModel* model,
                  int64_t received_ns, bool batch) {
  uint8_t buffer[1024];  // header-only reply: fingerprint + scalars + two bounded strings
  const ResponseHeader h = header_for(request_id, status, message, model, stats);
  BatchReplyHeader bh;
  bh.base = h;
  const size_t size = batch ? encode_batch_response(bh, 0, nullptr, nullptr, nullptr, buffer, sizeof(buffer))
                            : encode_response(h, nullptr, buffer, sizeof(buffer));
  count_and_publish(sink, stats, channel, buffer, size, status, received_ns, 0);
}

Worker::Worker(const WorkerOptions& options, const RequestLimits& limits,
               const ModelHolder* models, ReplySink* sink, DaemonStats* stats)
    : options_(options), limits_(limits), models_(models), sink_(sink), stats_(stats),
      values_(limits), batch_values_(limits), costs_(size_t(kMaxCandidates)),
      batch_stats_(size_t(kMaxCandidates)), batch_status_(size_t(kMaxCandidates), HGP_OK),
      gains_(std::max<size_t>(1, size_t(max_policy_steps(limits)) * size_t(limits.n_u) * size_t(limits.n_x))),
      reply_buffer_(batch_reply_capacity(limits)) {
  const size_t cost_doubles = hgp_cost_summary_size(limits.max_horizon) / sizeof(double);
  cost_memory_.resize(cost_doubles * size_t(kMaxCandidates));
  for (size_t c = 0; c < costs_.size(); ++c)
    hgp_cost_summary_bind(&costs_[c], limits.max_horizon, cost_memory_.data() + c * cost_doubles,
                          cost_doubles * sizeof(double));
  const size_t moment_bytes = hgp_moments_size(limits.n_x, limits.n_modes, limits.max_horizon);
  moments_.resize(size_t(max_moment_candidates(limits)));
  const size_t moment_doubles = moment_bytes / sizeof(double);
  moment_memory_.resize(std::max<size_t>(1, moment_doubles * moments_.size()));
  for (size_t c = 0; c < moments_.size() && moment_bytes > 0; ++c)
    hgp_moments_bind(&moments_[c], limits.n_x, limits.n_modes, limits.max_horizon,
                     moment_memory_.data() + c * moment_doubles, moment_bytes);
}

void Worker::run(RequestQueue* queue) {
  queue_ = queue;
  while (RequestSlot* slot = queue->pop()) {
    serve(*slot);
    queue->recycle(slot);
  }
}

void Worker::reply(const RequestSlot& slot, const ServingModel& model, ResponseStatus status,
                   const char* message, const hgp_rollout_result* result, int64_t queue_us,
                   int64_t compute_us, int mc_samples, int components,
                   const hgp_rollout_stats* rollout_stats) {
  ResponseHeader h = header_for(slot.view.request_id, status, message, &model, stats_);
  h.queue_us = queue_us;
  h.compute_us = compute_us;
  h.mc_samples = mc_samples;
  h.max_components = components;
  if (rollout_stats) {
    h.mass_pruned = rollout_stats->mass_pruned;
    h.mass_not_in_table = rollout_stats->mass_not_in_table;
  }
  const size_t size = encode_response(h, result, reply_buffer_.data(), reply_buffer_.size());
  const char* channel = reinterpret_cast<const char*>(slot.bytes.data()) +
                        slot.view.reply_channel_offset;
  count_and_publish(sink_, stats_, channel, reply_buffer_.data(), size, status, received_ns_,
                    deadline_ns_);
}

void Worker::serve(const RequestSlot& slot) {
  if (slot.batch_share) {
    help(static_cast<BatchShare*>(slot.batch_share), slot.batch_generation);
    return;
  }
  const std::shared_ptr<ServingModel> model = models_->get();  // no allocation: refcount only
  const RequestView& view = slot.view;
  received_ns_ = slot.received_ns;
  const int64_t deadline_us = view.deadline_us > 0 ? view.deadline_us : options_.default_deadline_us;
  deadline_ns_ = slot.received_ns + deadline_us * 1000;
  const int64_t start_ns = monotonic_ns();
  const int64_t queue_us = (start_ns - slot.received_ns) / 1000;
  const RequestLimits& limits = model->request_limits();
  char message[512];  // the encoder cuts at kMaxMessageLength
  if (view.batch) {
    serve_batch(slot, model, start_ns, queue_us);
    return;
  }

  // The request was validated against the model of its receipt; a reload since may have
  // changed the modes.
  if (view.initial_mode >= limits.n_modes) {
    std::snprintf(message, sizeof(message), "initial_mode %d outside -2..%d (the model's modes)",
                  view.initial_mode, limits.n_modes - 1);
    stats_->count_reject(RejectReason::kDimensionMismatch);
    reply(slot, *model, ResponseStatus::kModelMismatch, message, nullptr, queue_us, 0, 0, 0);
    return;
  }
  hgp_rollout_request request;
  Validation checked;
  if (!values_.decode(slot.bytes.data(), view, &request, &checked)) {
    stats_->count_reject(checked.reason);
    reply(slot, *model, ResponseStatus::kBadRequest, checked.message, nullptr, queue_us, 0, 0, 0);
    return;
  }

  AdmissionInput in = admission_input(view, limits, options_.min_mc_samples, model->tracker(), start_ns);
  const CostModel& cost = model->cost();
  // The reply must reach the client by the deadline: publishing it (estimated) and its
  // way to the client and decoding there (--delivery-margin-ms) come off the budget.
  const double reserve_s =
      cost.publish_s(max_response_bytes(limits.n_x, view.horizon, in.components)) +
      double(options_.delivery_margin_us) * 1e-6;
  in.budget_s = double(deadline_ns_ - start_ns) * 1e-9 - reserve_s;
  const Admission admission = admit(cost, in);
  if (admission.decision == Admission::kRefuse) {
    reply(slot, *model, ResponseStatus::kOverloaded, admission.message, nullptr, queue_us, 0,
          admission.mc_samples, admission.components);
    return;
  }

  request.mc_samples = admission.mc_samples;
  request.max_segments = admission.components;
  request.variance_at_centre = admission.propagation;
  // Finish computing in time to publish before the deadline; a rollout that falls behind
  // (the estimate was wrong, the machine got busy) makes its remaining steps cheaper,
  // down the admission's ladder, rather than stopping short.
  request.deadline_ns = deadline_ns_ - int64_t(reserve_s * 1e9);
  request.pace_min_mc_samples = options_.min_mc_samples;
  hgp_rollout_result* result = model->result(options_.index);
  // A batch of one: the same rollout as hgp_rollout, with the work counted as it ran.
  hgp_batch_request one{};
  one.base = request;
  one.n_candidates = 1;
  one.policies = &request.policy;
  hgp_batch_stats batch_stats{};
  const hgp_rollout_stats& rollout_stats = batch_stats.rollout;
  const int64_t cpu_start_ns = thread_cpu_ns();
  const hgp_status status = hgp_rollout_batch(model->model(), model->workspace(options_.index), &one, result,
                                              nullptr, nullptr, &batch_stats);
  const int64_t compute_us = (monotonic_ns() - start_ns) / 1000;
  // On CPU vs wall: a truncated rollout that ran all along was slowed by the machine, one
  // with much less CPU than wall time was kept off its core.
  const int64_t compute_cpu_us = (thread_cpu_ns() - cpu_start_ns) / 1000;
  const bool paced = rollout_stats.paced_at_step > 0;
  if (status == HGP_OK || status == HGP_ERR_DEADLINE) {
    // Priced as it ran, whatever rungs pacing took: the components of each step, at the
    // variance choice of that step, and the guard samples drawn.
    const double segment_steps = double(batch_stats.segment_steps);
    const double centre_steps = double(batch_stats.centre_segment_steps);
    // A single request starts at the UT; pacing only ever moves it to the centre variance.
    const double work_s = cost.fixed_s + (segment_steps - centre_steps) * cost.step_s(HGP_PROPAGATE_UNSCENTED) +
                          centre_steps * cost.step_s(HGP_PROPAGATE_CENTRE_VARIANCE) +
                          cost.per_sample_s * double(rollout_stats.guard_samples);
    model->tracker().record(admission.components, rollout_stats.steps_completed, segment_steps, work_s,
                            double(compute_us) * 1e-6, monotonic_ns());
  }
  // What the reply was computed with: the admission's rung, or the one pacing ended on.
  const int used_samples = paced ? rollout_stats.mc_samples : admission.mc_samples;
  const int used_components = paced ? rollout_stats.max_segments_used : admission.components;
  char paced_note[160] = "";
  if (paced)
    std::snprintf(paced_note, sizeof(paced_note),
                  "paced from step %d: %d samples, %d components%s", rollout_stats.paced_at_step,
                  used_samples, used_components,
                  rollout_stats.variance_at_centre_used ? ", centre variance" : "");

  ResponseStatus reply_status = ResponseStatus::kOk;
  const char* reply_message = "";
  const hgp_rollout_result* mixture = result;
  if (status == HGP_OK && (admission.decision == Admission::kDegraded || paced)) {
    reply_status = ResponseStatus::kDegraded;
    if (!paced) {
      reply_message = admission.message;
    } else {
      std::snprintf(message, sizeof(message), "%s%s%s",
                    admission.decision == Admission::kDegraded ? admission.message : "",
                    admission.decision == Admission::kDegraded ? "; " : "", paced_note);
      reply_message = message;
    }
  } else if (status == HGP_ERR_DEADLINE) {
    reply_status = ResponseStatus::kDeadlineTruncated;
    // The admission's message last: the encoder cuts at kMaxMessageLength.
    std::snprintf(message, sizeof(message),
                  "deadline of %lld us reached after %d of %d steps (%.1f ms, %.1f on CPU)%s%s%s%s",
                  static_cast<long long>(deadline_us), rollout_stats.steps_completed, view.horizon,
                  double(compute_us) * 1e-3, double(compute_cpu_us) * 1e-3, paced ? "; " : "", paced_note,
                  admission.decision == Admission::kDegraded ? "; " : "",
                  admission.decision == Admission::kDegraded ? admission.message : "");
    reply_message = message;
  } else if (status != HGP_OK) {
    mixture = nullptr;
    reply_message = hgp_status_message(status);
    if (status == HGP_ERR_MODEL_MISMATCH) {
      reply_status = ResponseStatus::kModelMismatch;
      stats_->count_reject(RejectReason::kDimensionMismatch);
    } else if (status == HGP_ERR_BAD_REQUEST || status == HGP_ERR_OVER_LIMIT) {
      reply_status = ResponseStatus::kBadRequest;
      stats_->count_reject(RejectReason::kRuntime);
    } else {
      reply_status = ResponseStatus::kInternalError;
      stats_->count_reject(RejectReason::kRuntime);
    }
  }
  reply(slot, *model, reply_status, reply_message, mixture, queue_us, compute_us, used_samples,
        used_components, mixture ? &rollout_stats : nullptr);
}

void Worker::reply_batch(const RequestSlot& slot, const ServingModel& model, ResponseStatus status,
                         const char* message, int32_t answered, int64_t queue_us, int64_t compute_us,
                         const hgp_rung& rung) {
  const RequestView& view = slot.view;
  BatchReplyHeader h;
  h.base = header_for(view.request_id, status, message, &model, stats_);
  h.base.queue_us = queue_us;
  h.base.compute_us = compute_us;
  h.base.mc_samples = rung.mc_samples;
  h.base.max_components = rung.max_segments;
  h.variance_at_centre = rung.variance_at_centre;
  h.paced_from_step = 0;  // batches are never paced (their random numbers stay common)
  h.reply_mode = view.reply_mode;
  h.horizon = view.horizon;
  h.cost_per_step = view.cost_per_step;
  const bool moments = view.reply_mode == kReplyMoments;
  if (moments && answered > int32_t(moments_.size())) answered = int32_t(moments_.size());
  const size_t size =
      encode_batch_response(h, answered, batch_stats_.data(), moments ? nullptr : costs_.data(),
                            moments ? moments_.data() : nullptr, reply_buffer_.data(), reply_buffer_.size());
  const char* channel = reinterpret_cast<const char*>(slot.bytes.data()) + view.reply_channel_offset;
  count_and_publish(sink_, stats_, channel, reply_buffer_.data(), size, status, received_ns_, deadline_ns_);
}

void Worker::compute_candidates(BatchShare& share) {
  hgp_workspace* workspace = share.model->workspace(options_.index);
  for (;;) {
    int c = 0;
    {
      std::lock_guard<std::mutex> lock(share.mutex);
      if (share.next >= share.request->n_candidates) return;
      c = share.next++;
    }
    hgp_batch_request one = *share.request;
    const hgp_policy policy = share.values->candidate(c, gains_.data());
    one.n_candidates = 1;
    one.policies = &policy;
    share.status[c] = hgp_rollout_batch(share.model->model(), workspace, &one, nullptr,
                                        share.moments ? &share.moment_outputs[c] : nullptr,
                                        share.moments ? nullptr : &share.costs[c], &share.stats[c]);
    if (share.status[c] != HGP_OK) {  // a deadline or an error: no point in the rest
      std::lock_guard<std::mutex> lock(share.mutex);
      share.next = share.request->n_candidates;
    }
  }
}

void Worker::help(BatchShare* share, uint64_t generation) {
  {
    std::lock_guard<std::mutex> lock(share->mutex);
    if (!share->open || share->generation != generation) return;  // done already
    ++share->active;
    ++share->joined;
  }
  compute_candidates(*share);
  std::lock_guard<std::mutex> lock(share->mutex);
  --share->active;
  share->idle.notify_all();
}

void Worker::serve_batch(const RequestSlot& slot, const std::shared_ptr<ServingModel>& model_ptr,
                         int64_t start_ns, int64_t queue_us) {
  const ServingModel& model = *model_ptr;
  const RequestView& view = slot.view;
  const RequestLimits& limits = model.request_limits();
  hgp_rung rung{0, HGP_PROPAGATE_UNSCENTED, 0, 0};
  hgp_batch_request request;
  Validation checked;
  if (!batch_values_.decode(slot.bytes.data(), view, &request, &checked)) {
    stats_->count_reject(checked.reason);
    reply_batch(slot, model, ResponseStatus::kBadRequest, checked.message, 0, queue_us, 0, rung);
    return;
  }
  const bool moments = view.reply_mode == kReplyMoments;
  if (moments && view.n_candidates > int32_t(moments_.size())) {  // the validator's size check prevents it
    stats_->count_reject(RejectReason::kCountOverLimit);
    reply_batch(slot, model, ResponseStatus::kBadRequest, "too many candidates for a moments reply", 0,
                queue_us, 0, rung);
    return;
  }
  AdmissionInput in = admission_input(view, limits, options_.min_mc_samples, model.tracker(), start_ns);
  in.exact = view.exact;
  in.candidates = view.n_candidates;
  const CostModel& cost = model.cost();
  const double reserve_s = cost.publish_s(batch_response_bytes(view, limits.n_modes)) +
                           double(options_.delivery_margin_us) * 1e-6;
  in.budget_s = double(deadline_ns_ - start_ns) * 1e-9 - reserve_s;
  const Admission admission = admit(cost, in);
  rung = hgp_rung{admission.mc_samples, admission.propagation, admission.components, 0};
  if (admission.decision == Admission::kRefuse) {
    reply_batch(slot, model, ResponseStatus::kOverloaded, admission.message, 0, queue_us, 0, rung);
    return;
  }
  request.base.mc_samples = rung.mc_samples;
  request.base.max_segments = rung.max_segments;
  request.base.variance_at_centre = rung.variance_at_centre;
  request.base.deadline_ns = deadline_ns_ - int64_t(reserve_s * 1e9);
  request.base.pace_min_mc_samples = 0;  // one rung for all: common random numbers
  // Candidate by candidate (the same seed each: exactly hgp_rollout_batch's numbers), here
  // and on the idle workers that answer a helper slot, so a deadline leaves the candidates
  // done so far.
  for (int32_t c = 0; c < view.n_candidates; ++c) {
    batch_status_[size_t(c)] = HGP_ERR_DEADLINE;  // not reached unless computed
    batch_stats_[size_t(c)] = hgp_batch_stats();
  }
  {
    std::lock_guard<std::mutex> lock(share_.mutex);
    ++share_.generation;
    share_.open = true;
    share_.active = 0;
    share_.joined = 0;
    share_.next = 0;
    share_.model = model_ptr;  // a refcount: no allocation
    share_.request = &request;
    share_.values = &batch_values_;
    share_.moments = moments;
    share_.costs = costs_.data();
    share_.moment_outputs = moments_.data();
    share_.stats = batch_stats_.data();
    share_.status = batch_status_.data();
  }
  const int helpers = queue_ ? std::min(options_.batch_helpers, view.n_candidates - 1) : 0;
  for (int h = 0; h < helpers; ++h) {
    RequestSlot* call = queue_->acquire();
    if (!call) break;  // a full queue: no help
    call->batch_share = &share_;
    call->batch_generation = share_.generation;
    call->received_ns = slot.received_ns;
    queue_->push(call);
  }
  compute_candidates(share_);
  {
    std::unique_lock<std::mutex> lock(share_.mutex);
    share_.open = false;
    share_.idle.wait(lock, [this] { return share_.active == 0; });
    share_.model.reset();
  }
  const bool helped = share_.joined > 0;  // read after the helpers are done
  hgp_status status = HGP_OK;
  int32_t answered = 0;
  double segment_steps = 0, guard_samples = 0;
  int steps_completed = 0;
  for (int32_t c = 0; c < view.n_candidates; ++c) {
    segment_steps += double(batch_stats_[size_t(c)].segment_steps);
    guard_samples += double(batch_stats_[size_t(c)].rollout.guard_samples);
    steps_completed += batch_stats_[size_t(c)].rollout.steps_completed;
    if (status == HGP_OK) status = batch_status_[size_t(c)];
    if (status == HGP_OK) answered = c + 1;
  }
  const int64_t compute_us = (monotonic_ns() - start_ns) / 1000;
  // Only a batch computed here alone says how fast this worker's core is.
  if ((status == HGP_OK || status == HGP_ERR_DEADLINE) && !helped)
    model.tracker().record(rung.max_segments, steps_completed, segment_steps,
                           double(view.n_candidates) * cost.fixed_s +
                               segment_steps * cost.step_s(rung.variance_at_centre) +
                               cost.per_sample_s * guard_samples,
                           double(compute_us) * 1e-6, monotonic_ns());
  ResponseStatus reply_status = ResponseStatus::kOk;
  const char* reply_message = "";
  char message[512];
  if (status == HGP_OK && admission.decision == Admission::kDegraded) {
    reply_status = ResponseStatus::kDegraded;
    reply_message = admission.message;
  } else if (status == HGP_ERR_DEADLINE) {
    reply_status = ResponseStatus::kDeadlineTruncated;
    std::snprintf(message, sizeof(message), "deadline reached after %d of %d candidates (%.1f ms)",
                  answered, view.n_candidates, double(compute_us) * 1e-3);
    reply_message = message;
  } else if (status != HGP_OK) {
    reply_message = hgp_status_message(status);
    if (status == HGP_ERR_BAD_REQUEST || status == HGP_ERR_OVER_LIMIT) {
      reply_status = ResponseStatus::kBadRequest;
    } else if (status == HGP_ERR_MODEL_MISMATCH) {
      reply_status = ResponseStatus::kModelMismatch;
    } else {
      reply_status = ResponseStatus::kInternalError;
    }
    stats_->count_reject(RejectReason::kRuntime);
  }
  reply_batch(slot, model, reply_status, reply_message, answered, queue_us, compute_us, rung);
}

}  // namespace hgpd
