// Replies encoded without the generated code read back bit for bit (through our reader
// and through the generated decode), and the reader refuses malformed replies.
#include <catch2/catch.hpp>

#include <random>

#include "daemon_test_support.hpp"
#include "hgp/rollout_response_t.hpp"
#include "response_encoder.hpp"
#include "response_reader.hpp"

namespace {

// A result with random values: 3 steps of 1, 2 and 3 components, capacity 4.
struct FakeResult {
  FakeResult(int n_x, uint64_t seed) : n(n_x) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    const int steps = 3, cap = 4;
    counts = {1, 2, 3};
    modes.assign(size_t(steps * cap), -7);
    weights.assign(size_t(steps * cap), 0);
    means.assign(size_t(steps * cap * n), 0);
    covs.assign(size_t(steps * cap * n * n), 0);
    for (int t = 0; t < steps; ++t)
      for (int c = 0; c < counts[size_t(t)]; ++c) {
        const size_t i = size_t(t * cap + c);
        modes[i] = c;
        weights[i] = 1.0 / counts[size_t(t)];
        for (int a = 0; a < n; ++a) means[i * size_t(n) + size_t(a)] = normal(rng);
        for (int a = 0; a < n; ++a)
          for (int b = 0; b <= a; ++b)
            covs[i * size_t(n * n) + size_t(a * n + b)] = covs[i * size_t(n * n) + size_t(b * n + a)] = normal(rng);
      }
    result.capacity_steps = steps;
    result.capacity_segments = cap;
    result.n_x = n;
    result.steps_written = steps;
    result.n_components = counts.data();
    result.mode = modes.data();
    result.weight = weights.data();
    result.mean = means.data();
    result.cov = covs.data();
  }
  int n;
  std::vector<int32_t> counts, modes;
  std::vector<double> weights, means, covs;
  hgp_rollout_result result{};
};

std::vector<uint8_t> encode(const hgpd::ResponseHeader& h, const hgp_rollout_result* r) {
  std::vector<uint8_t> buffer(hgpd::max_response_bytes(r ? r->n_x : 0, 2, 4));
  const size_t size = hgpd::encode_response(h, r, buffer.data(), buffer.size());
  REQUIRE(size > 0);
  buffer.resize(size);
  return buffer;
}

}  // namespace

TEST_CASE("a reply reads back bit for bit, covariances expanded from the triangle", "[daemon][reply]") {
  FakeResult fake(3, 5);
  hgpd::ResponseHeader h;
  h.request_id = -123456789012345LL;
  h.sequence = 77;
  h.status = hgpd::ResponseStatus::kDegraded;
  h.message = "fewer samples";
  h.model_checksum = 0xdeadbeef;
  h.model_name = "m";
  h.compute_us = 12;
  h.mass_pruned = 3.5e-7;
  h.mass_not_in_table = 0.25;
  h.daemon_id = -0x0123456789abcdefLL;
  const std::vector<uint8_t> bytes = encode(h, &fake.result);
  hgpd::RolloutResponse r;
  std::string error;
  REQUIRE(hgpd::read_response(bytes.data(), bytes.size(), &r, &error));
  CHECK(r.request_id == h.request_id);
  CHECK(r.sequence == 77);
  CHECK(r.status == hgpd::ResponseStatus::kDegraded);
  CHECK(r.message == "fewer samples");
  CHECK(r.model_checksum == 0xdeadbeef);
  CHECK(r.mass_pruned == 3.5e-7);
  CHECK(r.mass_not_in_table == 0.25);
  CHECK(r.daemon_id == h.daemon_id);
  REQUIRE(r.n_steps() == 3);
  CHECK(r.n_components == std::vector<int32_t>{1, 2, 3});
  size_t c = 0;
  for (int t = 0; t < 3; ++t)
    for (int k = 0; k < fake.counts[size_t(t)]; ++k, ++c) {
      const size_t i = size_t(t * 4 + k);
      CHECK(r.mode[c] == fake.modes[i]);
      CHECK(r.weight[c] == fake.weights[i]);
      for (int a = 0; a < 3; ++a) CHECK(r.mean[c * 3 + size_t(a)] == fake.means[i * 3 + size_t(a)]);
      for (int a = 0; a < 9; ++a) CHECK(r.cov[c * 9 + size_t(a)] == fake.covs[i * 9 + size_t(a)]);
    }

  // The generated decoder agrees on the layout.
  hgp::rollout_response_t generated;
  REQUIRE(generated.decode(bytes.data(), 0, int(bytes.size())) == int(bytes.size()));
  CHECK(generated.n_total == 6);
  CHECK(generated.n_cov == 6);
  CHECK(generated.mass_pruned == 3.5e-7);
  CHECK(generated.mass_not_in_table == 0.25);
  CHECK(generated.cov[5][5] == fake.covs[size_t(2 * 4 + 2) * 9 + 8]);
  CHECK(generated.daemon_id == h.daemon_id);
}

TEST_CASE("an error reply has no mixture and fits the refusal buffer", "[daemon][reply]") {
  hgpd::ResponseHeader h;
  const std::string long_message(1000, 'x');  // cut at 255
  h.message = long_message.c_str();
  h.status = hgpd::ResponseStatus::kBadRequest;
  const std::vector<uint8_t> bytes = encode(h, nullptr);
  CHECK(bytes.size() < 1024);
  hgpd::RolloutResponse r;
  std::string error;
  REQUIRE(hgpd::read_response(bytes.data(), bytes.size(), &r, &error));
  CHECK(r.message.size() == hgpd::kMaxMessageLength);
  CHECK(r.n_steps() == 0);
}

TEST_CASE("max_response_bytes bounds a full reply and a small buffer is refused", "[daemon][reply]") {
  FakeResult fake(3, 6);
  hgpd::ResponseHeader h;
  std::vector<uint8_t> buffer(hgpd::max_response_bytes(3, 2, 4));
  const size_t size = hgpd::encode_response(h, &fake.result, buffer.data(), buffer.size());
  CHECK(size > 0);
  CHECK(hgpd::encode_response(h, &fake.result, buffer.data(), size - 1) == 0);
  // Arm-sized figures of the issue: T = 100, 4 components, 14-D.
  CHECK(hgpd::max_response_bytes(14, 100, 4) < 400000);
}

TEST_CASE("the reply reader refuses truncation and counts beyond the message", "[daemon][reply]") {
  FakeResult fake(2, 7);
  const std::vector<uint8_t> bytes = encode(hgpd::ResponseHeader(), &fake.result);
  for (size_t n = 0; n < bytes.size(); ++n) {
    std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + long(n));
    hgpd::RolloutResponse r;
    std::string error;
    CHECK_FALSE(hgpd::read_response(prefix.data(), prefix.size(), &r, &error));
  }
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 5000; ++trial) {
    std::vector<uint8_t> damaged = bytes;
    damaged[8 + rng() % (damaged.size() - 8)] = uint8_t(rng());
    hgpd::RolloutResponse r;
    std::string error;
    hgpd::read_response(damaged.data(), damaged.size(), &r, &error);  // must not crash
  }
}
