// Structural validation of raw requests: every count is checked against the limits and
// the message length before anything is decoded; malformed input never crashes.
#include <catch2/catch.hpp>

#include <random>

#include "daemon_test_support.hpp"
#include "request_validator.hpp"
#include "wire.hpp"

using hgpd::RejectReason;

namespace {

hgpd::Validation check(const std::vector<uint8_t>& bytes, hgpd::RequestView* view = nullptr) {
  hgpd::RequestView local;
  hgpd::Validation v;
  hgpd::validate_request(bytes.data(), bytes.size(), hgpd_test::small_limits(), view ? view : &local, &v);
  return v;
}

// Byte offset of the int32 count that follows the reply channel (n_x).
size_t n_x_offset(const hgp::rollout_request_t& r) { return 8 + 8 + 8 + 4 + r.reply_channel.size() + 1; }

}  // namespace

TEST_CASE("a well-formed request validates and its view points at the values", "[daemon][validator]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 20);
  r.x0_mean = {0.25, -3.5};
  r.n_u_bounds = 1;
  r.u_min = {-1};
  r.u_max = {2};
  const std::vector<uint8_t> bytes = hgpd_test::encode(r);
  hgpd::RequestView view;
  const hgpd::Validation v = check(bytes, &view);
  REQUIRE(v.ok());
  CHECK(view.request_id == 42);
  CHECK(std::string(reinterpret_cast<const char*>(bytes.data()) + view.reply_channel_offset) == "TEST_REPLY");
  CHECK(view.horizon == 20);
  CHECK(hgpd::load_be_double(bytes.data() + view.x0_mean_offset + 8) == -3.5);
  CHECK(hgpd::load_be_double(bytes.data() + view.u_max_offset) == 2.0);
  CHECK(bytes.size() <= hgpd::max_request_bytes(hgpd_test::small_limits()));
}

// One entry per state x_0..x_50, as hgp-plan writes a policy: the runtime takes
// n_steps >= horizon (hgp.h), so the daemon does.
TEST_CASE("a time-varying policy of horizon + 1 entries at the largest horizon fits a queue slot",
          "[daemon][validator]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 50);
  r.policy_steps = 51;
  r.K.assign(51, r.K[0]);
  r.k.assign(51, r.k[0]);
  r.S.assign(51, r.S[0]);
  r.reply_channel = std::string(63, 'C');
  r.n_u_bounds = 1;
  r.u_min = {-1};
  r.u_max = {1};
  const std::vector<uint8_t> bytes = hgpd_test::encode(r);
  const hgpd::Validation v = check(bytes);
  INFO(v.message);
  CHECK(v.ok());
  CHECK(bytes.size() == hgpd::max_request_bytes(hgpd_test::small_limits()));

  r.policy_steps = 52;
  r.K.push_back(r.K[0]);
  r.k.push_back(r.k[0]);
  r.S.push_back(r.S[0]);
  CHECK(check(hgpd_test::encode(r)).reason == RejectReason::kCountOverLimit);
}

TEST_CASE("wrong fingerprint is refused, and answered when the header still reads", "[daemon][validator]") {
  std::vector<uint8_t> bytes = hgpd_test::encode(hgpd_test::good_request(2, 1, 10));
  bytes[3] ^= 0x40;
  const hgpd::Validation v = check(bytes);
  CHECK(v.reason == RejectReason::kFingerprint);
  CHECK(v.answerable);
  CHECK(std::string(v.message).find("fingerprint") != std::string::npos);
}

TEST_CASE("counts over the limits or the dimensions of the model are named", "[daemon][validator]") {
  const hgp::rollout_request_t good = hgpd_test::good_request(2, 1, 10);
  const size_t at = n_x_offset(good);
  struct Case {
    const char* what;
    size_t offset;   // int32 to overwrite
    int32_t value;
    RejectReason expected;
  };
  const size_t horizon = at + 8, initial_mode = at + 12 + 8 * 2 + 8 * 4;
  const size_t policy_steps = initial_mode + 4;
  const Case cases[] = {
      {"n_x of another model", at, 3, RejectReason::kDimensionMismatch},
      {"n_x negative", at, -1, RejectReason::kDimensionMismatch},
      {"n_x huge", at, 0x7fffffff, RejectReason::kDimensionMismatch},
      {"n_u of another model", at + 4, 2, RejectReason::kDimensionMismatch},
      {"horizon over the limit", horizon, 51, RejectReason::kHorizon},
      {"horizon zero", horizon, 0, RejectReason::kHorizon},
      {"initial mode past the modes", initial_mode, 3, RejectReason::kDimensionMismatch},
      {"initial mode below -2 (from the guard)", initial_mode, -3, RejectReason::kDimensionMismatch},
      {"policy steps huge", policy_steps, 0x7fffffff, RejectReason::kCountOverLimit},
      {"policy steps negative", policy_steps, -5, RejectReason::kCountOverLimit},
      {"policy steps shorter than the horizon", policy_steps, 5, RejectReason::kCountOverLimit},
      {"policy steps within limits but absent", policy_steps, 40, RejectReason::kTruncated},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    std::vector<uint8_t> bytes = hgpd_test::encode(good);
    hgpd::store_be32(bytes.data() + c.offset, uint32_t(c.value));
    const hgpd::Validation v = check(bytes);
    CHECK(v.reason == c.expected);
    CHECK(v.answerable);
    CHECK(v.message[0] != 0);
  }
}

TEST_CASE("options over the limits, bounds of the wrong size and trailing bytes", "[daemon][validator]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.mc_samples = 129;
  CHECK(check(hgpd_test::encode(r)).reason == RejectReason::kCountOverLimit);
  r = hgpd_test::good_request(2, 1, 10);
  r.max_components = 5;
  CHECK(check(hgpd_test::encode(r)).reason == RejectReason::kCountOverLimit);
  r = hgpd_test::good_request(2, 1, 10);
  r.deadline_us = -1;
  CHECK(check(hgpd_test::encode(r)).reason == RejectReason::kBadValue);
  r = hgpd_test::good_request(2, 1, 10);
  std::vector<uint8_t> bytes = hgpd_test::encode(r);
  bytes.push_back(0);
  CHECK(check(bytes).reason == RejectReason::kTrailingBytes);
  r.reply_channel = "has space";
  CHECK(check(hgpd_test::encode(r)).reason == RejectReason::kBadHeader);
  CHECK_FALSE(check(hgpd_test::encode(r)).answerable);
}

TEST_CASE("every truncation of a good request is refused without reading past the end", "[daemon][validator]") {
  const std::vector<uint8_t> bytes = hgpd_test::encode(hgpd_test::good_request(2, 1, 10));
  for (size_t n = 0; n < bytes.size(); ++n) {
    // An exact-size heap copy so a sanitizer build catches any read past the end.
    std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + long(n));
    hgpd::RequestView view;
    hgpd::Validation v;
    hgpd::validate_request(prefix.data(), prefix.size(), hgpd_test::small_limits(), &view, &v);
    CHECK_FALSE(v.ok());
  }
}

TEST_CASE("random bytes and random damage never validate by accident or crash", "[daemon][validator]") {
  std::mt19937_64 rng(2024);
  const std::vector<uint8_t> good = hgpd_test::encode(hgpd_test::good_request(2, 1, 10));
  int answerable = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<uint8_t> bytes;
    if (trial % 2 == 0) {
      bytes.resize(size_t(rng() % 600));
      for (uint8_t& b : bytes) b = uint8_t(rng());
    } else {
      bytes = good;  // a good message with a few bytes changed after the fingerprint
      for (int k = 0; k < 3; ++k) bytes[8 + rng() % (bytes.size() - 8)] = uint8_t(rng());
    }
    hgpd::RequestView view;
    hgpd::Validation v;
    hgpd::validate_request(bytes.data(), bytes.size(), hgpd_test::small_limits(), &view, &v);
    if (trial % 2 == 0) CHECK_FALSE(v.ok());
    if (!v.ok() && v.answerable) ++answerable;
    if (v.ok()) {  // damage only in values: every offset must still lie inside the message
      CHECK(view.u_max_offset + 8 * size_t(view.n_u_bounds) <= bytes.size());
    }
  }
  CHECK(answerable > 0);
}

TEST_CASE("a reserved reply channel is refused and not answerable", "[daemon][validator]") {
  for (const char* channel : {"HGP_STATUS", "HGP_ROLLOUT_REQUEST", "HGP_ROBOT_STATE"}) {
    INFO(channel);
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 20);
    r.reply_channel = channel;
    const hgpd::Validation v = check(hgpd_test::encode(r));
    CHECK(v.reason == RejectReason::kReservedChannel);
    CHECK_FALSE(v.answerable);
    CHECK_THAT(std::string(v.message), Catch::Contains(std::string("reply channel ") + channel + " is one of hgp's own"));
  }
}
