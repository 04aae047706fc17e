// Other daemons' statuses are read without the generated decode: the fields the group
// needs round-trip from encode_status, and truncated, damaged or foreign messages are
// refused without a crash or an allocation sized by the wire.
#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "hgp/daemon_status_t.hpp"
#include "status_reader.hpp"
#include "status_report.hpp"
#include "wire.hpp"

namespace {

std::vector<uint8_t> sample_status(hgpd::DaemonStats* stats) {
  stats->daemon_id = 0x1122334455667788LL;
  stats->received = 1000;
  stats->served = 321;
  stats->not_owner = 679;
  stats->statuses_ignored = 2;
  hgpd::StatusContext c;
  c.workers = 2;
  c.queue_capacity = 8;
  c.queue_depth = 3;
  c.request_channel = "ROBOT1_REQ";
  c.membership = hgpd::Membership::kLeaving;
  c.status_period_us = 100000;
  c.group_size = 3;
  c.extra_counts = {{"udp_malformed", 5}};
  return hgpd::encode_status(c, stats);
}

}  // namespace

TEST_CASE("a status reads back: id, channel, membership, period, load and group counters", "[daemon][status]") {
  hgpd::DaemonStats stats;
  const std::vector<uint8_t> bytes = sample_status(&stats);
  hgpd::PeerStatus s;
  const char* why = "";
  REQUIRE(hgpd::read_status(bytes.data(), bytes.size(), &s, &why));
  CHECK(s.daemon_id == 0x1122334455667788LL);
  CHECK(std::string(s.request_channel) == "ROBOT1_REQ");
  CHECK(s.membership == hgpd::Membership::kLeaving);
  CHECK(s.status_period_us == 100000);
  CHECK(s.group_size == 3);
  CHECK(s.received == 1000);
  CHECK(s.served == 321);
  CHECK(s.not_owner == 679);
  CHECK(s.statuses_ignored == 2);
  CHECK(s.queue_depth == 3);
  CHECK(s.queue_capacity == 8);
  CHECK(s.workers == 2);
  // The generated decode (what lcm-spy and other LCM tools use) agrees on the layout.
  hgp::daemon_status_t generated;
  REQUIRE(generated.decode(bytes.data(), 0, int(bytes.size())) == int(bytes.size()));
  CHECK(generated.daemon_id == s.daemon_id);
  CHECK(generated.request_channel == "ROBOT1_REQ");
  CHECK(generated.membership == hgp::daemon_status_t::MEMBERSHIP_LEAVING);
  CHECK(generated.not_owner == 679);
}

TEST_CASE("truncated, padded, foreign and damaged statuses are refused", "[daemon][status]") {
  hgpd::DaemonStats stats;
  const std::vector<uint8_t> bytes = sample_status(&stats);
  hgpd::PeerStatus s;
  const char* why = "";
  for (size_t n = 0; n < bytes.size(); ++n) CHECK_FALSE(hgpd::read_status(bytes.data(), n, &s, &why));
  std::vector<uint8_t> padded = bytes;
  padded.push_back(0);
  CHECK_FALSE(hgpd::read_status(padded.data(), padded.size(), &s, &why));
  CHECK(std::string(why) == "trailing bytes");
  std::vector<uint8_t> foreign = bytes;
  foreign[3] ^= 0x40;
  CHECK_FALSE(hgpd::read_status(foreign.data(), foreign.size(), &s, &why));
  // A membership outside the constants.
  std::vector<uint8_t> bad_membership = bytes;
  // membership (int16) sits before period (8), 6 int32 and 2 int64 at the end.
  const size_t at = bytes.size() - (2 + 8 + 6 * 4 + 2 * 8);
  bad_membership[at] = 0;
  bad_membership[at + 1] = 7;
  CHECK_FALSE(hgpd::read_status(bad_membership.data(), bad_membership.size(), &s, &why));
  CHECK(std::string(why) == "membership");
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 5000; ++trial) {
    std::vector<uint8_t> damaged = bytes;
    for (int k = 0; k < 3; ++k) damaged[8 + rng() % (damaged.size() - 8)] = uint8_t(rng());
    hgpd::read_status(damaged.data(), damaged.size(), &s, &why);  // must not crash
  }
}

TEST_CASE("a reject-reason count of two billion is refused before anything is read", "[daemon][status]") {
  hgpd::DaemonStats stats;
  std::vector<uint8_t> bytes = sample_status(&stats);
  hgpd::PeerStatus s;
  const char* why = "";
  REQUIRE(hgpd::read_status(bytes.data(), bytes.size(), &s, &why));
  // Find n_reject_reasons: the first int32 whose value is the number of reasons encoded.
  hgp::daemon_status_t generated;
  REQUIRE(generated.decode(bytes.data(), 0, int(bytes.size())) > 0);
  const uint32_t n = uint32_t(generated.n_reject_reasons);
  size_t at = 0;
  for (size_t i = 8; i + 4 <= bytes.size() && !at; ++i)
    if (hgpd::load_be32(bytes.data() + i) == n && hgpd::load_be32(bytes.data() + i + 4) > 0 &&
        hgpd::load_be32(bytes.data() + i + 4) < 64)
      at = i;
  REQUIRE(at > 0);
  hgpd::store_be32(bytes.data() + at, 0x7fffffff);
  CHECK_FALSE(hgpd::read_status(bytes.data(), bytes.size(), &s, &why));
}
