// The live set and the rendezvous hash: every request has exactly one owner among the
// members, a member's departure moves only its share, silence expires a member after 3 of
// its periods, and members of other models, channels or still joining share nothing.
#include <catch2/catch.hpp>

#include <cstring>
#include <memory>
#include <set>
#include <vector>

#include "daemon_test_support.hpp"
#include "group_membership.hpp"

using hgpd::GroupMembership;
using hgpd::Membership;
using hgpd::PeerStatus;

namespace {

constexpr int64_t kMs = 1000000;
constexpr int64_t kCrc = 0x1234abcd;

PeerStatus status_of(int64_t id, int64_t crc = kCrc, Membership m = Membership::kServing,
                     const char* channel = "HGP_ROLLOUT_REQUEST", int64_t period_us = 100000) {
  PeerStatus s;
  s.daemon_id = id;
  s.model_checksum = crc;
  s.membership = m;
  std::strcpy(s.request_channel, channel);
  s.status_period_us = period_us;
  return s;
}

// n members that have all heard each other at time 0 (period 100 ms).
std::vector<std::unique_ptr<GroupMembership>> group_of(const std::vector<int64_t>& ids) {
  std::vector<std::unique_ptr<GroupMembership>> g;
  for (int64_t id : ids) {
    g.emplace_back(new GroupMembership(id, "HGP_ROLLOUT_REQUEST"));
    g.back()->set_model(kCrc);
    g.back()->set_serving(true);
  }
  for (auto& m : g)
    for (int64_t id : ids) m->on_status(status_of(id), 0);
  return g;
}

int owner_of(const std::vector<std::unique_ptr<GroupMembership>>& g, int64_t request, int64_t now) {
  int owner = -1, owners = 0;
  for (size_t i = 0; i < g.size(); ++i)
    if (g[i]->owns(request, now)) {
      owner = int(i);
      ++owners;
    }
  return owners == 1 ? owner : -1 - owners;
}

}  // namespace

TEST_CASE("rendezvous weights are the protocol's: golden values from an independent implementation",
          "[daemon][group]") {
  // Computed with a separate Python implementation of the SplitMix64 finalizer mix.
  CHECK(hgpd::rendezvous_weight(1, 1) == 0x5c52bd4054e958c9ULL);
  CHECK(hgpd::rendezvous_weight(0x0123456789abcdefLL, 42) == 0x639cf9e1e4c31fdcULL);
  CHECK(hgpd::rendezvous_weight(-1, -7) == 0xc99214873ced9c88ULL);
  CHECK(hgpd::rendezvous_weight(0x7fffffffffffffffLL, 123456789) == 0x2f0b74ed2fd9fbc2ULL);
}

TEST_CASE("daemon ids are distinct per process start and print as 16 hex digits", "[daemon][group]") {
  std::set<int64_t> ids;
  for (int i = 0; i < 100; ++i) ids.insert(hgpd::new_daemon_id());
  CHECK(ids.size() == 100);
  CHECK(ids.count(0) == 0);
  CHECK(hgpd::format_daemon_id(0x00ab) == "00000000000000ab");
  CHECK(hgpd::format_daemon_id(-1) == "ffffffffffffffff");
}

TEST_CASE("each request has exactly one owner among three members, each with a share", "[daemon][group]") {
  auto g = group_of({101, 202, 303});
  int share[3] = {0, 0, 0};
  for (int64_t r = 1; r <= 3000; ++r) {
    const int owner = owner_of(g, r * 7919, 50 * kMs);
    REQUIRE(owner >= 0);
    ++share[owner];
  }
  for (int s : share) {
    CHECK(s > 800);  // 1000 expected; a hash with a bias would show here
    CHECK(s < 1200);
  }
  for (auto& m : g) CHECK(m->group_size(50 * kMs) == 3);
}

TEST_CASE("a member leaving moves only its own share", "[daemon][group]") {
  auto g = group_of({101, 202, 303});
  std::vector<int> before;
  for (int64_t r = 1; r <= 2000; ++r) before.push_back(owner_of(g, r, 10 * kMs));
  // 202 announces it is leaving: the other two drop it at once.
  for (auto& m : g) m->on_status(status_of(202, kCrc, Membership::kLeaving), 20 * kMs);
  g.erase(g.begin() + 1);
  int moved = 0;
  for (int64_t r = 1; r <= 2000; ++r) {
    const int now = owner_of(g, r, 30 * kMs);
    REQUIRE(now >= 0);
    const int was = before[size_t(r - 1)];
    if (was == 1) {
      ++moved;
    } else {
      CHECK(now == (was == 0 ? 0 : 1));  // indices after the erase
    }
  }
  CHECK(moved > 500);
}

TEST_CASE("a silent member is out after 3 of its periods, and expire() names it", "[daemon][group]") {
  GroupMembership self(1, "HGP_ROLLOUT_REQUEST");
  self.set_model(kCrc);
  self.set_serving(true);
  self.on_status(status_of(2, kCrc, Membership::kServing, "HGP_ROLLOUT_REQUEST", 100000), 0);
  CHECK(self.group_size(299 * kMs) == 2);
  CHECK(self.group_size(301 * kMs) == 1);
  int64_t gone[4];
  CHECK(self.expire(250 * kMs, gone, 4) == 0);
  REQUIRE(self.expire(301 * kMs, gone, 4) == 1);
  CHECK(gone[0] == 2);
  // Alone again: owns everything.
  for (int64_t r = 0; r < 100; ++r) CHECK(self.owns(r, 302 * kMs));
}

TEST_CASE("only serving members of the same model and request channel share the requests", "[daemon][group]") {
  GroupMembership self(1, "HGP_ROLLOUT_REQUEST");
  self.set_model(kCrc);
  self.set_serving(true);
  using Event = GroupMembership::Event;
  CHECK(self.on_status(status_of(1), 0).kind == Event::kNone);  // its own status
  CHECK(self.on_status(status_of(2, kCrc, Membership::kServing, "OTHER_GROUP"), 0).kind == Event::kNone);
  CHECK(self.on_status(status_of(3, kCrc, Membership::kJoining), 0).kind == Event::kJoiningPeer);
  const Event other_model = self.on_status(status_of(4, kCrc + 1), 0);
  CHECK(other_model.kind == Event::kJoined);
  CHECK_FALSE(other_model.same_model);
  CHECK(self.group_size(kMs) == 1);
  for (int64_t r = 0; r < 200; ++r) CHECK(self.owns(r, kMs));
  // Member 4 reloads to this model: from then on it shares.
  CHECK(self.on_status(status_of(4, kCrc), 2 * kMs).same_model);
  CHECK(self.group_size(3 * kMs) == 2);
  int mine = 0;
  for (int64_t r = 0; r < 200; ++r) mine += self.owns(r, 3 * kMs) ? 1 : 0;
  CHECK(mine > 50);
  CHECK(mine < 150);
}

TEST_CASE("a joining daemon owns nothing; an unreadable request id is everyone's", "[daemon][group]") {
  GroupMembership self(1, "HGP_ROLLOUT_REQUEST");
  self.set_model(kCrc);
  CHECK_FALSE(self.owns(5, 0));
  CHECK(self.group_size(0) == 0);
  const std::vector<uint8_t> request = hgpd_test::encode(hgpd_test::good_request(2, 1, 10));
  CHECK_FALSE(self.owns_message(request.data(), request.size(), 0));
  self.set_serving(true);
  CHECK(self.owns_message(request.data(), request.size(), 0));
  int64_t id = 0;
  REQUIRE(hgpd::peek_request_id(request.data(), request.size(), &id));
  CHECK(id == 42);
  // Too short, or another type: the validator refuses it in every member, unanswered.
  self.set_serving(false);
  CHECK(self.owns_message(request.data(), 23, 0));
  std::vector<uint8_t> other = request;
  other[0] ^= 1;
  CHECK(self.owns_message(other.data(), other.size(), 0));
}

TEST_CASE("a daemon owns from its own serving announcement on and stops at its own leaving one",
          "[daemon][group]") {
  GroupMembership self(1, "HGP_ROLLOUT_REQUEST");
  self.set_model(kCrc);
  using Event = GroupMembership::Event;
  CHECK(self.on_status(status_of(1, kCrc, Membership::kJoining), 0).kind == Event::kNone);
  CHECK_FALSE(self.owns(9, 0));
  CHECK(self.on_status(status_of(1), 0).kind == Event::kSelfServing);
  CHECK(self.serving());
  CHECK(self.owns(9, 0));
  CHECK(self.on_status(status_of(1), 0).kind == Event::kNone);  // every later period
  CHECK(self.on_status(status_of(1, kCrc, Membership::kLeaving), 0).kind == Event::kSelfLeaving);
  CHECK_FALSE(self.owns(9, 0));
  CHECK(self.group_size(0) == 0);
}

TEST_CASE("more peers than the table holds are reported and ignored", "[daemon][group]") {
  GroupMembership self(1, "HGP_ROLLOUT_REQUEST");
  self.set_model(kCrc);
  self.set_serving(true);
  for (int i = 0; i < GroupMembership::kMaxPeers; ++i)
    CHECK(self.on_status(status_of(100 + i), 0).kind == GroupMembership::Event::kJoined);
  CHECK(self.on_status(status_of(5000), 0).kind == GroupMembership::Event::kFull);
  CHECK(self.group_size(kMs) == GroupMembership::kMaxPeers + 1);
}
