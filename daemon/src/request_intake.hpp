// request_intake.hpp - what the LCM receive thread does with each raw request message:
// validate it structurally, answer it at once if it is malformed or the queue is full,
// else copy it into a free queue slot for the workers. Independent of LCM, so tests can
// feed it bytes directly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "daemon_stats.hpp"
#include "model_holder.hpp"
#include "reply_sink.hpp"
#include "request_queue.hpp"

namespace hgpd {

class RequestIntake {
 public:
  RequestIntake(const ModelHolder* models, RequestQueue* queue, ReplySink* sink,
                DaemonStats* stats)
      : models_(models), queue_(queue), sink_(sink), stats_(stats) {}

  // Channels this daemon listens or announces on besides hgp's defaults: a reply there is
  // refused like one on a reserved channel.
  void set_own_channels(const std::string& request_channel, const std::string& status_channel) {
    own_channels_[0] = request_channel;
    own_channels_[1] = status_channel;
  }

  // Handles one message received at received_ns (CLOCK_MONOTONIC).
  void on_message(const uint8_t* data, size_t size, int64_t received_ns);
  // Answers a message of message_bytes, too large to be a request this daemon serves, from
  // its start (start_size bytes, what its first fragment carried): its id and reply channel.
  void on_oversized(const uint8_t* start, size_t start_size, size_t message_bytes,
                    int64_t received_ns);

 private:  bool is_own_channel(const char* name, size_t length) const;

  const ModelHolder* models_;
  RequestQueue* queue_;
  ReplySink* sink_;
  DaemonStats* stats_;
  std::string own_channels_[2];
};

}  // namespace hgpd
