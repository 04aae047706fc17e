// Value checks of a structurally valid request: NaN/Inf, symmetric PSD covariances,
// bounds; and the copy into the runtime's request.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "daemon_test_support.hpp"
#include "request_values.hpp"

using hgpd::RejectReason;

namespace {

RejectReason decode(const hgp::rollout_request_t& r, hgp_rollout_request* out = nullptr) {
  const std::vector<uint8_t> bytes = hgpd_test::encode(r);
  hgpd::RequestView view;
  hgpd::Validation v;
  hgpd::validate_request(bytes.data(), bytes.size(), hgpd_test::small_limits(), &view, &v);
  REQUIRE(v.ok());
  hgpd::RequestValues values(hgpd_test::small_limits());
  hgp_rollout_request request;
  values.decode(bytes.data(), view, out ? out : &request, &v);
  return v.reason;
}

}  // namespace

TEST_CASE("a good request decodes into the runtime's request", "[daemon][values]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10, 99);
  r.x0_mean = {1.5, -2};
  r.mc_samples = 64;
  hgp_rollout_request q;
  REQUIRE(decode(r, &q) == RejectReason::kNone);
  CHECK(q.horizon == 10);
  CHECK(q.seed == 99);
  CHECK(q.mc_samples == 64);
  CHECK(q.policy.u_min == nullptr);
}

TEST_CASE("NaN, Inf and huge values anywhere are refused", "[daemon][values]") {
  const double bad[] = {std::nan(""), std::numeric_limits<double>::infinity(), -1e300};
  for (double b : bad) {
    hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
    r.x0_mean[1] = b;
    CHECK(decode(r) == RejectReason::kNonFinite);
    r = hgpd_test::good_request(2, 1, 10);
    r.K[0][0][1] = b;
    CHECK(decode(r) == RejectReason::kNonFinite);
    r = hgpd_test::good_request(2, 1, 10);
    r.x0_cov[0][1] = r.x0_cov[1][0] = b;
    CHECK(decode(r) == RejectReason::kNonFinite);
    r = hgpd_test::good_request(2, 1, 10);
    r.ut_kappa = b;
    CHECK(decode(r) == RejectReason::kNonFinite);
  }
}

TEST_CASE("covariances must be symmetric positive semi-definite", "[daemon][values]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.x0_cov = {{1, 2}, {2, 1}};  // eigenvalues 3 and -1
  CHECK(decode(r) == RejectReason::kNotPsd);
  r.x0_cov = {{1, 0.5}, {0.4, 1}};
  CHECK(decode(r) == RejectReason::kNotPsd);
  r.x0_cov = {{-1e-3, 0}, {0, 1}};
  CHECK(decode(r) == RejectReason::kNotPsd);
  r.x0_cov = {{0, 0}, {0, 0}};  // a known start state: singular but PSD
  CHECK(decode(r) == RejectReason::kNone);
  r = hgpd_test::good_request(2, 1, 10);
  r.S[0][0][0] = -1e-6;
  CHECK(decode(r) == RejectReason::kNotPsd);
  r.S[0][0][0] = 0;  // a deterministic policy
  CHECK(decode(r) == RejectReason::kNone);
}

TEST_CASE("u_min above u_max and a negative UT alpha are refused", "[daemon][values]") {
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  r.n_u_bounds = 1;
  r.u_min = {1};
  r.u_max = {0};
  CHECK(decode(r) == RejectReason::kBadValue);
  r = hgpd_test::good_request(2, 1, 10);
  r.ut_alpha = -1;
  CHECK(decode(r) == RejectReason::kBadValue);
}
