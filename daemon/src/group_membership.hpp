// group_membership.hpp - the live set of daemons on one request channel and the
// rendezvous (highest random weight) hash that gives each request to exactly one of them.
//
// Every hgpd announces itself in its status (daemon id, model CRC, period, membership).
// A member is live while its last status is younger than 3 of its own periods. A request
// is served by the live member serving this daemon's model whose weight
// rendezvous_weight(member id, request id) is highest (ties: the larger id); the others
// drop it and count it. When a member goes, only its share moves. daemon/README.md
// ("Running several daemons") gives the protocol and what a client sees meanwhile.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>

#include "group_protocol.hpp"
#include "status_reader.hpp"

namespace hgpd {

// The request id of a raw hgp.rollout_request_t: false when the bytes are too short or
// carry another fingerprint (then the validator refuses them, and nobody can answer).
bool peek_request_id(const uint8_t* data, size_t size, int64_t* request_id);

class GroupMembership {
 public:
  static constexpr int kMaxPeers = 64;        // more are ignored (and reported)
  static constexpr int kTimeoutPeriods = 3;   // a member is out after this many silent periods

  GroupMembership(int64_t self_id, const std::string& request_channel);

  // This daemon's model (at start and after a reload): only members serving the same
  // model share its requests.
  void set_model(int64_t checksum);
  // False while joining: this daemon owns nothing until it has learnt the set.
  void set_serving(bool serving);
  bool serving() const;

  struct Event {
    enum Kind { kNone, kJoined, kLeft, kJoiningPeer, kFull, kSelfServing, kSelfLeaving } kind = kNone;
    int64_t id = 0;
    int64_t checksum = 0;  // the peer's model
    bool same_model = true;
  };
  // A status heard on the status channel at now_ns (CLOCK_MONOTONIC). Statuses of other
  // request channels are ignored (kNone). This daemon's own come back through the same
  // socket as the requests, so the members all see it at the same point of the request
  // stream: hearing its own `serving` it starts owning its share, hearing its own
  // `leaving` it stops (kSelfServing, kSelfLeaving). The handover is then exact where
  // multicast keeps one order for every receiver (one host).
  Event on_status(const PeerStatus& status, int64_t now_ns);
  // Removes members not heard for kTimeoutPeriods of their periods; writes up to
  // `capacity` of their ids to *expired and returns how many went.
  int expire(int64_t now_ns, int64_t* expired, int capacity);

  // True when this daemon serves request_id now.
  bool owns(int64_t request_id, int64_t now_ns) const;
  // The same for a raw request message; true when its id cannot be read (the validator
  // then drops it unanswered in every member, so no reply is duplicated).
  bool owns_message(const uint8_t* data, size_t size, int64_t now_ns) const;
  // Live members serving this daemon's model, itself included when serving.
  int group_size(int64_t now_ns) const;

  int64_t self_id() const { return self_id_; }

 private:
  struct Peer {
    int64_t id = 0;
    int64_t checksum = 0;
    int64_t expires_ns = 0;
  };
  int find(int64_t id) const;  // index in peers_, or -1
  void remove(int index);

  const int64_t self_id_;
  const std::string channel_;
  mutable std::mutex mutex_;  // the receive thread decides; the main thread reports
  int64_t checksum_ = 0;
  bool serving_ = false;
  Peer peers_[kMaxPeers];
  int n_peers_ = 0;
};

}  // namespace hgpd
