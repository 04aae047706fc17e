// rollout_client.hpp - one LCM client of hgpd: publishes requests on its request channel
// and collects the replies on its own reply channel, matched by request id. Used by
// hgp-client and by the end-to-end tests. Not thread-safe; one per thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include <lcm/lcm.h>

#include "channels.hpp"
#include "hgp/rollout_request_t.hpp"
#include "response_reader.hpp"

namespace hgpd {

class RolloutClient {
 public:
  RolloutClient() = default;
  ~RolloutClient();
  RolloutClient(const RolloutClient&) = delete;
  RolloutClient& operator=(const RolloutClient&) = delete;

  // Opens LCM (reply_url may equal url) and subscribes to a fresh reply channel.
  bool open(const std::string& url, const std::string& reply_url, std::string* error);
  const std::string& reply_channel() const { return reply_channel_; }
  // Where requests go (default HGP_ROLLOUT_REQUEST: hgpd --request-channel).
  void set_request_channel(const std::string& channel) { request_channel_ = channel; }
  // SO_RCVBUF the kernel granted the reply socket (-1 unknown).
  int64_t recv_buffer_granted() const { return recv_buf_granted_; }

  // Sets request->reply_channel and a fresh request_id (returned), and publishes it.
  bool send(hgp::rollout_request_t* request, int64_t* request_id, std::string* error);
  // Publishes raw bytes on the request channel (tests send malformed messages with it).
  bool send_raw(const uint8_t* data, size_t size, std::string* error);

  // Waits up to timeout_ms for the reply to request_id.
  bool wait(int64_t request_id, int timeout_ms, RolloutResponse* response, std::string* error);
  // send + wait.
  bool call(hgp::rollout_request_t* request, int timeout_ms, RolloutResponse* response,
            std::string* error);
  // Replies that arrived so far, by request id (wait() takes its reply out of here).
  std::map<int64_t, RolloutResponse>& received() { return received_; }
  // Handles incoming messages for up to timeout_ms (0 = what is there now).
  void poll(int timeout_ms);
  // The same with a microsecond timeout, for callers that must act at a precise time.
  void poll_us(int64_t timeout_us);
  int64_t malformed_replies() const { return malformed_; }
  // Every well-formed reply decoded, duplicates included (received() keeps the last one
  // per id): minus the distinct ids answered, what a group of daemons answered twice.
  int64_t replies_decoded() const { return decoded_; }

 private:
  static void on_reply(const lcm_recv_buf_t* rbuf, const char* channel, void* user);

  lcm_t* lcm_ = nullptr;
  lcm_t* reply_lcm_ = nullptr;
  lcm_subscription_t* subscription_ = nullptr;
  std::string reply_channel_;
  std::string request_channel_ = kRequestChannel;
  int64_t next_id_ = 0;
  int64_t recv_buf_granted_ = -1;
  int64_t malformed_ = 0;
  int64_t decoded_ = 0;
  std::string last_error_;
  std::map<int64_t, RolloutResponse> received_;
};

}  // namespace hgpd
