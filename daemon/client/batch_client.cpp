#include "batch_client.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "channels.hpp"

namespace hgpd {

BatchClient::~BatchClient() {
  if (subscription_) lcm_unsubscribe(lcm_, subscription_);
  if (lcm_) lcm_destroy(lcm_);
}

bool BatchClient::open(const std::string& url, std::string* error) {
  lcm_ = lcm_create(url.c_str());
  if (!lcm_) {
    *error = "cannot open LCM at " + url;
    return false;
  }
  std::random_device entropy;
  const uint64_t nonce = (uint64_t(entropy()) << 16) ^ uint64_t(entropy());
  char channel[64];
  std::snprintf(channel, sizeof(channel), "HGP_BATCH_REPLY_%d_%012llx", int(getpid()),
                static_cast<unsigned long long>(nonce & 0xffffffffffffULL));
  reply_channel_ = channel;
  next_id_ = int64_t((uint64_t(entropy()) << 20) & 0x3fffffffffffffffULL);
  subscription_ = lcm_subscribe(lcm_, reply_channel_.c_str(), &BatchClient::on_reply, this);
  if (!subscription_) {
    *error = "cannot subscribe to " + reply_channel_;
    return false;
  }
  lcm_subscription_set_queue_capacity(subscription_, 256);
  return true;
}

void BatchClient::on_reply(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  BatchClient* self = static_cast<BatchClient*>(user);
  BatchResponse response;
  std::string error;
  if (!read_batch_response(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, &response, &error)) {
    ++self->malformed_;
    self->last_error_ = error;
    return;
  }
  self->received_[response.request_id] = {std::move(response), size_t(rbuf->data_size)};
}

bool BatchClient::send(hgp::rollout_batch_request_t* request, int64_t* request_id, size_t* bytes,
                       std::string* error) {
  request->reply_channel = reply_channel_;
  request->request_id = ++next_id_;
  request->utime = int64_t(std::chrono::duration_cast<std::chrono::microseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
  const int size = request->getEncodedSize();
  std::vector<uint8_t> wire(size_t(size > 0 ? size : 0));
  if (size <= 0 || request->encode(wire.data(), 0, size) != size) {
    *error = "the batch request does not encode (array sizes disagree with their counts)";
    return false;
  }
  if (lcm_publish(lcm_, kRequestChannel, wire.data(), unsigned(wire.size())) != 0) {
    *error = "lcm_publish failed";
    return false;
  }
  *request_id = request->request_id;
  if (bytes) *bytes = wire.size();
  return true;
}

bool BatchClient::wait(int64_t request_id, int timeout_ms, BatchResponse* response, size_t* bytes,
                       std::string* error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    auto found = received_.find(request_id);
    if (found != received_.end()) {
      *response = std::move(found->second.first);
      if (bytes) *bytes = found->second.second;
      received_.erase(found);
      return true;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      *error = "no batch reply within " + std::to_string(timeout_ms) + " ms";
      if (malformed_ > 0) *error += "; " + std::to_string(malformed_) + " malformed replies: " + last_error_;
      return false;
    }
    lcm_handle_timeout(lcm_, int(left));
  }
}

}  // namespace hgpd
