#include "rollout_client.hpp"

#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <vector>

#include "clock.hpp"
#include "channels.hpp"
#include "lcm_url.hpp"

namespace hgpd {

RolloutClient::~RolloutClient() {
  if (subscription_) lcm_unsubscribe(reply_lcm_, subscription_);
  if (reply_lcm_ && reply_lcm_ != lcm_) lcm_destroy(reply_lcm_);
  if (lcm_) lcm_destroy(lcm_);
}

bool RolloutClient::open(const std::string& url, const std::string& reply_url,
                         std::string* error) {
  UdpmUrl parsed;
  if (!parse_udpm_url(reply_url, &parsed, error)) return false;
  lcm_ = lcm_create(url.c_str());
  if (!lcm_) {
    *error = "cannot open LCM at " + url;
    return false;
  }
  reply_lcm_ = reply_url == url ? lcm_ : lcm_create(reply_url.c_str());
  if (!reply_lcm_) {
    *error = "cannot open LCM at " + reply_url;
    return false;
  }
  // A channel and ids no other client picks: pid plus 48 random bits.
  std::random_device entropy;
  const uint64_t nonce = (uint64_t(entropy()) << 16) ^ uint64_t(entropy());
  char channel[64];
  std::snprintf(channel, sizeof(channel), "HGP_REPLY_%d_%012llx", int(getpid()),
                static_cast<unsigned long long>(nonce & 0xffffffffffffULL));
  reply_channel_ = channel;
  next_id_ = int64_t((uint64_t(entropy()) << 20) & 0x3fffffffffffffffULL);
  subscription_ = lcm_subscribe(reply_lcm_, reply_channel_.c_str(), &RolloutClient::on_reply, this);
  if (!subscription_) {
    *error = "cannot subscribe to " + reply_channel_;
    return false;
  }
  lcm_subscription_set_queue_capacity(subscription_, 4096);
  recv_buf_granted_ = claim_recv_buffer(parsed);
  return true;
}

void RolloutClient::on_reply(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  RolloutClient* self = static_cast<RolloutClient*>(user);
  RolloutResponse response;
  std::string error;
  if (!read_response(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, &response,
                     &error)) {
    ++self->malformed_;
    self->last_error_ = error;
    return;
  }
  response.arrived_ns = monotonic_ns();
  ++self->decoded_;
  const int64_t id = response.request_id;
  self->received_[id] = std::move(response);
}

bool RolloutClient::send(hgp::rollout_request_t* request, int64_t* request_id,
                         std::string* error) {
  request->reply_channel = reply_channel_;
  request->request_id = ++next_id_;
  request->utime = std::chrono::duration_cast<std::chrono::microseconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
  *request_id = request->request_id;
  std::vector<uint8_t> bytes(size_t(request->getEncodedSize()));
  if (request->encode(bytes.data(), 0, int(bytes.size())) < 0) {
    *error = "request does not encode (array sizes disagree with their counts)";
    return false;
  }
  return send_raw(bytes.data(), bytes.size(), error);
}

bool RolloutClient::send_raw(const uint8_t* data, size_t size, std::string* error) {
  if (lcm_publish(lcm_, request_channel_.c_str(), data, static_cast<unsigned int>(size)) != 0) {
    *error = "lcm_publish failed";
    return false;
  }
  return true;
}

void RolloutClient::poll(int timeout_ms) { lcm_handle_timeout(reply_lcm_, timeout_ms); }

void RolloutClient::poll_us(int64_t timeout_us) {
  if (timeout_us < 0) timeout_us = 0;
  pollfd p{lcm_get_fileno(reply_lcm_), POLLIN, 0};
  const timespec timeout{time_t(timeout_us / 1000000), long(timeout_us % 1000000) * 1000};
  if (ppoll(&p, 1, &timeout, nullptr) > 0) lcm_handle_timeout(reply_lcm_, 0);
}

bool RolloutClient::wait(int64_t request_id, int timeout_ms, RolloutResponse* response,
                         std::string* error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    auto found = received_.find(request_id);
    if (found != received_.end()) {
      *response = std::move(found->second);
      received_.erase(found);
      return true;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      *error = "no reply within " + std::to_string(timeout_ms) + " ms (is hgpd running on this LCM URL?)";
      if (malformed_ > 0) *error += "; " + std::to_string(malformed_) + " malformed replies: " + last_error_;
      return false;
    }
    lcm_handle_timeout(reply_lcm_, int(left));
  }
}

bool RolloutClient::call(hgp::rollout_request_t* request, int timeout_ms,
                         RolloutResponse* response, std::string* error) {
  int64_t id = 0;
  return send(request, &id, error) && wait(id, timeout_ms, response, error);
}

}  // namespace hgpd
