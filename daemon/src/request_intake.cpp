#include "request_intake.hpp"

#include <cstdio>
#include <cstring>

#include "worker.hpp"

namespace hgpd {

bool RequestIntake::is_own_channel(const char* name, size_t length) const {
  for (const std::string& c : own_channels_)
    if (c.size() == length && std::memcmp(c.data(), name, length) == 0) return true;
  return false;
}

void RequestIntake::on_message(const uint8_t* data, size_t size, int64_t received_ns) {
  const std::shared_ptr<ServingModel> model = models_->get();
  // Queue slots are sized for batch requests too; a single request is held to its own size.
  if (size > max_request_bytes(model->request_limits()) && !is_batch_request(data, size)) {
    on_oversized(data, size, size, received_ns);
    return;
  }
  stats_->received.fetch_add(1);
  RequestView view;
  Validation validation;
  validate_request(data, size, model->request_limits(), &view, &validation);
  const char* channel = reinterpret_cast<const char*>(data) + view.reply_channel_offset;
  if (validation.answerable && is_own_channel(channel, view.reply_channel_length)) {
    stats_->count_reject(RejectReason::kReservedChannel);
    stats_->dropped_unanswerable.fetch_add(1);
    return;
  }
  if (!validation.ok()) {
    stats_->count_reject(validation.reason);
    if (!validation.answerable) {
      stats_->dropped_unanswerable.fetch_add(1);
      return;
    }
    const ResponseStatus status = is_model_mismatch(validation.reason)
                                      ? ResponseStatus::kModelMismatch
                                      : ResponseStatus::kBadRequest;
    send_refusal(sink_, stats_, channel, view.request_id, status, validation.message,
                 model.get(), received_ns, view.batch);
    return;
  }
  RequestSlot* slot = size <= queue_->slot_bytes() ? queue_->acquire() : nullptr;
  if (!slot) {
    send_refusal(sink_, stats_, channel, view.request_id, ResponseStatus::kOverloaded,
                 "queue full: the daemon is at capacity, retry later", model.get(), received_ns,
                 view.batch);
    return;
  }
  std::memcpy(slot->bytes.data(), data, size);
  slot->size = size;
  slot->view = view;
  slot->received_ns = received_ns;
  queue_->push(slot);
}

void RequestIntake::on_oversized(const uint8_t* start, size_t start_size, size_t message_bytes,
                                 int64_t received_ns) {
  stats_->received.fetch_add(1);
  const std::shared_ptr<ServingModel> model = models_->get();
  RequestView view;
  Validation validation;
  // The start reads as a truncated request: when what it does hold is already refused (a
  // dimension or a horizon the model cannot serve) that is the better answer, else the size.
  validate_request(start, start_size, model->request_limits(), &view, &validation);
  const bool says_why = !validation.ok() && validation.reason != RejectReason::kTruncated &&
                        validation.reason != RejectReason::kTrailingBytes;
  const RejectReason reason = says_why ? validation.reason : RejectReason::kOversized;
  stats_->count_reject(reason);
  if (!validation.answerable) {
    stats_->dropped_unanswerable.fetch_add(1);
    return;
  }
  char message[512];  // the encoder cuts at kMaxMessageLength
  std::snprintf(message, sizeof(message),
                "request of %zu bytes exceeds %zu, the largest this daemon reads for its model "
                "and --max-horizon%s%s",
                message_bytes,
                is_batch_request(start, start_size) ? max_queued_request_bytes(model->request_limits())
                                                    : max_request_bytes(model->request_limits()),
                says_why ? ": " : "",
                says_why ? validation.message : "");
  const char* channel = reinterpret_cast<const char*>(start) + view.reply_channel_offset;
  if (is_own_channel(channel, view.reply_channel_length)) {
    stats_->dropped_unanswerable.fetch_add(1);
    return;
  }
  send_refusal(sink_, stats_, channel, view.request_id,
               is_model_mismatch(reason) ? ResponseStatus::kModelMismatch : ResponseStatus::kBadRequest,
               message, model.get(), received_ns, view.batch);
}

}  // namespace hgpd
