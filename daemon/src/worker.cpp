#include "worker.hpp"

#include <algorithm>
#include <cstdio>

#include "admission.hpp"
#include "clock.hpp"
#include "response_encoder.hpp"

namespace hgpd {
namespace {

ResponseHeader header_for(int64_t request_id, ResponseStatus status, const char* message,
                          const ServingModel* model, DaemonStats* stats) {
  ResponseHeader h;
  h.request_id = request_id;
  h.sequence = stats->next_sequence();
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

}  // namespace

void send_refusal(ReplySink* sink, DaemonStats* stats, const char* channel, int64_t request_id,
                  ResponseStatus status, const char* message, const ServingModel* model,
                  int64_t received_ns) {
  uint8_t buffer[1024];  // header-only reply: fingerprint + scalars + two bounded strings
  const ResponseHeader h = header_for(request_id, status, message, model, stats);
  const size_t size = encode_response(h, nullptr, buffer, sizeof(buffer));
  count_and_publish(sink, stats, channel, buffer, size, status, received_ns, 0);
}

Worker::Worker(const WorkerOptions& options, const RequestLimits& limits,
               const ModelHolder* models, ReplySink* sink, DaemonStats* stats)
    : options_(options), limits_(limits), models_(models), sink_(sink), stats_(stats),
      values_(limits),
      reply_buffer_(max_response_bytes(limits.n_x, limits.max_horizon, limits.max_components)) {}

void Worker::run(RequestQueue* queue) {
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
  const std::shared_ptr<ServingModel> model = models_->get();  // no allocation: refcount only
  const RequestView& view = slot.view;
  received_ns_ = slot.received_ns;
  const int64_t deadline_us = view.deadline_us > 0 ? view.deadline_us : options_.default_deadline_us;
  deadline_ns_ = slot.received_ns + deadline_us * 1000;
  const int64_t start_ns = monotonic_ns();
  const int64_t queue_us = (start_ns - slot.received_ns) / 1000;
  const RequestLimits& limits = model->request_limits();
  char message[512];  // the encoder cuts at kMaxMessageLength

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

  AdmissionInput in;
  in.horizon = view.horizon;
  in.mc_samples = view.mc_samples > 0 ? view.mc_samples : limits.max_mc_samples;
  in.components = view.max_components > 0 ? view.max_components : limits.max_components;
  in.min_mc_samples = options_.min_mc_samples;
  in.n_modes = limits.n_modes;
  in.tracker = &model->tracker();
  in.now_ns = start_ns;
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
  request.variance_at_centre = admission.centre_variance ? 1 : 0;
  // Finish computing in time to publish before the deadline; a rollout that falls behind
  // (the estimate was wrong, the machine got busy) makes its remaining steps cheaper,
  // down the admission's ladder, rather than stopping short.
  request.deadline_ns = deadline_ns_ - int64_t(reserve_s * 1e9);
  request.pace_min_mc_samples = options_.min_mc_samples;
  hgp_rollout_result* result = model->result(options_.index);
  hgp_rollout_stats rollout_stats;
  const int64_t cpu_start_ns = thread_cpu_ns();
  const hgp_status status =
      hgp_rollout(model->model(), model->workspace(options_.index), &request, result, &rollout_stats);
  const int64_t compute_us = (monotonic_ns() - start_ns) / 1000;
  // On CPU vs wall: a truncated rollout that ran all along was slowed by the machine, one
  // with much less CPU than wall time was kept off its core.
  const int64_t compute_cpu_us = (thread_cpu_ns() - cpu_start_ns) / 1000;
  const bool paced = rollout_stats.paced_at_step > 0;
  if (status == HGP_OK || status == HGP_ERR_DEADLINE) {
    // Step t ran the components alive at t (result->n_components[t]); paced steps are
    // priced at the rung the rollout ended on (a lower bound of their work).
    const int paced_from = paced ? rollout_stats.paced_at_step - 1 : rollout_stats.steps_completed;
    double segment_steps = 0, paced_segment_steps = 0;
    for (int t = 0; t < rollout_stats.steps_completed; ++t)
      (t < paced_from ? segment_steps : paced_segment_steps) += result->n_components[t];
    const double work_s =
        cost.work_s(segment_steps, admission.mc_samples, admission.centre_variance) +
        paced_segment_steps * (cost.step_s(rollout_stats.variance_at_centre_used != 0) +
                               cost.per_sample_s * rollout_stats.mc_samples);
    model->tracker().record(admission.components, rollout_stats.steps_completed,
                            segment_steps + paced_segment_steps, work_s, double(compute_us) * 1e-6,
                            monotonic_ns());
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

}  // namespace hgpd
