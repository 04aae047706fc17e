// batch_client.hpp - one LCM client of hgpd for batch requests: publishes
// rollout_batch_request_t on HGP_ROLLOUT_REQUEST and collects rollout_batch_response_t
// on its own reply channel, matched by request id. Not thread-safe; one per thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include <lcm/lcm.h>

#include "batch_response.hpp"
#include "hgp/rollout_batch_request_t.hpp"

namespace hgpd {

class BatchClient {
 public:
  BatchClient() = default;
  ~BatchClient();
  BatchClient(const BatchClient&) = delete;
  BatchClient& operator=(const BatchClient&) = delete;

  bool open(const std::string& url, std::string* error);
  // Sets the reply channel and a fresh request id (returned) and publishes; *bytes (may be
  // NULL) gets the request's size.
  bool send(hgp::rollout_batch_request_t* request, int64_t* request_id, size_t* bytes, std::string* error);
  // Waits up to timeout_ms for the reply to request_id; *bytes (may be NULL) its size.
  bool wait(int64_t request_id, int timeout_ms, BatchResponse* response, size_t* bytes, std::string* error);

 private:
  static void on_reply(const lcm_recv_buf_t* rbuf, const char* channel, void* user);

  lcm_t* lcm_ = nullptr;
  lcm_subscription_t* subscription_ = nullptr;
  std::string reply_channel_;
  int64_t next_id_ = 0;
  int64_t malformed_ = 0;
  std::string last_error_;
  std::map<int64_t, std::pair<BatchResponse, size_t>> received_;
};

}  // namespace hgpd
