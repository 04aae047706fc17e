#include "group_membership.hpp"

#include <algorithm>
#include <cstring>

#include "request_validator.hpp"
#include "wire.hpp"

namespace hgpd {

bool peek_request_id(const uint8_t* data, size_t size, int64_t* request_id) {
  // fingerprint, utime, request_id: the first 24 bytes (lcm_types/hgp_rollout_request_t.lcm).
  if (size < 24 || int64_t(load_be64(data)) != request_fingerprint()) return false;
  *request_id = int64_t(load_be64(data + 16));
  return true;
}

GroupMembership::GroupMembership(int64_t self_id, const std::string& request_channel)
    : self_id_(self_id), channel_(request_channel) {}

void GroupMembership::set_model(int64_t checksum) {
  std::lock_guard<std::mutex> lock(mutex_);
  checksum_ = checksum;
}

void GroupMembership::set_serving(bool serving) {
  std::lock_guard<std::mutex> lock(mutex_);
  serving_ = serving;
}

bool GroupMembership::serving() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return serving_;
}

int GroupMembership::find(int64_t id) const {
  for (int i = 0; i < n_peers_; ++i)
    if (peers_[i].id == id) return i;
  return -1;
}

void GroupMembership::remove(int index) { peers_[index] = peers_[--n_peers_]; }

GroupMembership::Event GroupMembership::on_status(const PeerStatus& s, int64_t now_ns) {
  Event e;
  if (channel_ != s.request_channel) return e;
  e.id = s.daemon_id;
  e.checksum = s.model_checksum;
  std::lock_guard<std::mutex> lock(mutex_);
  if (s.daemon_id == self_id_) {
    if (s.membership == Membership::kServing && !serving_) {
      serving_ = true;
      e.kind = Event::kSelfServing;
    } else if (s.membership == Membership::kLeaving) {
      serving_ = false;
      e.kind = Event::kSelfLeaving;
    }
    return e;
  }
  e.same_model = s.model_checksum == checksum_;
  const int at = find(s.daemon_id);
  if (s.membership == Membership::kLeaving) {
    if (at >= 0) {
      remove(at);
      e.kind = Event::kLeft;
    }
    return e;
  }
  if (s.membership == Membership::kJoining) {
    e.kind = Event::kJoiningPeer;  // not a member yet; it wants to hear ours
    return e;
  }
  // The reader refuses periods <= 0; an hour bounds the rest.
  const int64_t period_ns = std::min<int64_t>(s.status_period_us, 3600LL * 1000000) * 1000;
  const int64_t expires = now_ns + kTimeoutPeriods * period_ns;
  if (at >= 0) {
    const bool model_changed = peers_[at].checksum != s.model_checksum;
    peers_[at].checksum = s.model_checksum;
    peers_[at].expires_ns = expires;
    if (model_changed) e.kind = Event::kJoined;  // reported again: it serves another model now
    return e;
  }
  if (n_peers_ == kMaxPeers) {
    e.kind = Event::kFull;
    return e;
  }
  peers_[n_peers_++] = Peer{s.daemon_id, s.model_checksum, expires};
  e.kind = Event::kJoined;
  return e;
}

int GroupMembership::expire(int64_t now_ns, int64_t* expired, int capacity) {
  std::lock_guard<std::mutex> lock(mutex_);
  int gone = 0;
  for (int i = n_peers_ - 1; i >= 0; --i)
    if (peers_[i].expires_ns < now_ns) {
      if (gone < capacity) expired[gone] = peers_[i].id;
      ++gone;
      remove(i);
    }
  return gone;
}

bool GroupMembership::owns(int64_t request_id, int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!serving_) return false;
  const uint64_t mine = rendezvous_weight(self_id_, request_id);
  for (int i = 0; i < n_peers_; ++i) {
    const Peer& p = peers_[i];
    if (p.checksum != checksum_ || p.expires_ns < now_ns) continue;
    const uint64_t w = rendezvous_weight(p.id, request_id);
    if (w > mine || (w == mine && p.id > self_id_)) return false;
  }
  return true;
}

bool GroupMembership::owns_message(const uint8_t* data, size_t size, int64_t now_ns) const {
  int64_t id = 0;
  return !peek_request_id(data, size, &id) || owns(id, now_ns);
}

int GroupMembership::group_size(int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  int n = serving_ ? 1 : 0;
  for (int i = 0; i < n_peers_; ++i)
    if (peers_[i].checksum == checksum_ && peers_[i].expires_ns >= now_ns) ++n;
  return n;
}

}  // namespace hgpd
