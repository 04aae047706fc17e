// daemon_test_support.hpp - shared pieces of the daemon tests: small synthetic models
// (tests/lib/synthetic_model.hpp), well-formed requests, a reply sink that keeps what is
// published, and the in-process library rollout the daemon's answers are compared with.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "hgp/hgp.h"
#include "model_spec.hpp"
#include "hgp/rollout_request_t.hpp"
#include "reply_sink.hpp"
#include "request_validator.hpp"
#include "response_reader.hpp"
#include "synthetic_model.hpp"

namespace hgpd_test {

// True in a private network namespace (only `lo` in /proc/net/dev): the only place the
// tests may send multicast.
inline bool only_loopback_interfaces() {
  std::ifstream dev("/proc/net/dev");
  std::string line;
  int interfaces = 0;
  bool only_loopback = true;
  while (std::getline(dev, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    ++interfaces;
    std::string name = line.substr(0, colon);
    name.erase(0, name.find_first_not_of(' '));
    if (name != "lo") only_loopback = false;
  }
  return interfaces > 0 && only_loopback;
}

// 2-D state, 1-D action, 3 modes: small enough that a rollout takes well under 1 ms.
inline hgp_test::SyntheticSizes small_sizes() {
  hgp_test::SyntheticSizes s;
  s.n_x = 2;
  s.n_u = 1;
  s.n_modes = 3;
  s.n_transitions = 3;
  s.n_inducing = 8;
  s.n_sv = 30;
  return s;
}

// The request limits of a daemon serving small_model(): horizon 50, 4 components, 128 samples.
inline hgpd::RequestLimits small_limits() {
  hgpd::RequestLimits l;
  l.n_x = 2;
  l.n_u = 1;
  l.n_modes = 3;
  l.max_horizon = 50;
  l.max_components = 4;
  l.max_mc_samples = 128;
  return l;
}

inline hgp::ModelSpec small_model(uint64_t seed = 1) {
  hgp::ModelSpec m = hgp_test::synthetic_model(small_sizes(), seed);
  m.name = "daemon-test-" + std::to_string(seed);
  return m;
}

// A file under /tmp, removed when the object goes.
struct TempFile {
  explicit TempFile(const std::string& stem)
      : path("/tmp/hgpd_test_" + std::to_string(getpid()) + "_" + stem) {}
  ~TempFile() { std::remove(path.c_str()); }
  std::string path;
};

inline bool save(const hgp::ModelSpec& spec, const std::string& path) {
  std::string error;
  return hgp::save_model(spec, path, &error);
}

// A well-formed request for an (n_x, n_u) model: p(x0) near the origin, a stabilising
// time-invariant policy with a little noise.
inline hgp::rollout_request_t good_request(int n_x, int n_u, int horizon, int64_t seed = 7) {
  hgp::rollout_request_t r;
  r.utime = 0;
  r.request_id = 42;
  r.reply_channel = "TEST_REPLY";
  r.n_x = n_x;
  r.n_u = n_u;
  r.horizon = horizon;
  r.x0_mean.assign(size_t(n_x), 0.05);
  r.x0_cov.assign(size_t(n_x), std::vector<double>(size_t(n_x), 0.0));
  for (int i = 0; i < n_x; ++i) r.x0_cov[size_t(i)][size_t(i)] = 1e-3;
  r.initial_mode = 0;
  r.policy_steps = 1;
  r.K.assign(1, std::vector<std::vector<double>>(size_t(n_u), std::vector<double>(size_t(n_x), -0.1)));
  r.k.assign(1, std::vector<double>(size_t(n_u), 0.01));
  r.S.assign(1, std::vector<std::vector<double>>(size_t(n_u), std::vector<double>(size_t(n_u), 0.0)));
  for (int i = 0; i < n_u; ++i) r.S[0][size_t(i)][size_t(i)] = 1e-4;
  r.n_u_bounds = 0;
  r.mc_samples = 0;
  r.max_components = 0;
  r.deadline_us = 0;
  r.seed = seed;
  r.ut_alpha = 0;
  r.ut_beta = 0;
  r.ut_kappa = 0;
  return r;
}

inline std::vector<uint8_t> encode(const hgp::rollout_request_t& r) {
  std::vector<uint8_t> bytes(size_t(r.getEncodedSize()));
  r.encode(bytes.data(), 0, int(bytes.size()));
  return bytes;
}

// Keeps every published reply (thread-safe). reserve() first where allocation is counted.
class CapturingSink : public hgpd::ReplySink {
 public:
  struct Reply {
    std::string channel;
    std::vector<uint8_t> bytes;
  };
  bool publish(const char* channel, const uint8_t* data, size_t size) override {
    std::lock_guard<std::mutex> lock(mutex_);
    replies_.push_back(Reply{channel, std::vector<uint8_t>(data, data + size)});
    return true;
  }
  std::vector<Reply> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Reply> out;
    out.swap(replies_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<Reply> replies_;
};

// Counts replies only, into memory fixed in advance: publish() never allocates.
class CountingSink : public hgpd::ReplySink {
 public:
  bool publish(const char*, const uint8_t* data, size_t size) override {
    ++count;
    last_size = size;
    std::memcpy(last.data(), data, std::min(size, last.size()));
    return true;
  }
  int count = 0;
  size_t last_size = 0;
  std::vector<uint8_t> last = std::vector<uint8_t>(size_t(1) << 21);
};

inline hgpd::RolloutResponse read(const std::vector<uint8_t>& bytes) {
  hgpd::RolloutResponse r;
  std::string error;
  if (!hgpd::read_response(bytes.data(), bytes.size(), &r, &error)) r.message = "UNREADABLE " + error;
  return r;
}

// The same request run by the library in-process, with its own workspace.
struct LibraryRollout {
  LibraryRollout(const std::string& model_path, const hgp_limits& limits,
                 const hgp::rollout_request_t& r, int mc_samples, int max_segments) {
    char error[256];
    if (hgp_model_load_file(model_path.c_str(), &model, error, sizeof(error)) != HGP_OK) return;
    hgp_workspace_new(model, &limits, &workspace);
    n_x = r.n_x;
    memory.resize(hgp_result_size(r.n_x, limits.max_horizon, limits.max_segments) / 8 + 1);
    hgp_result_bind(&result, r.n_x, limits.max_horizon, limits.max_segments, memory.data(),
                    memory.size() * 8);
    for (auto& row : r.x0_cov) cov.insert(cov.end(), row.begin(), row.end());
    for (auto& step : r.K)
      for (auto& row : step) K.insert(K.end(), row.begin(), row.end());
    for (auto& step : r.k) k.insert(k.end(), step.begin(), step.end());
    for (auto& step : r.S)
      for (auto& row : step) S.insert(S.end(), row.begin(), row.end());
    hgp_rollout_request q;
    hgp_rollout_request_init(&q);
    q.horizon = r.horizon;
    q.x0_mean = r.x0_mean.data();
    q.x0_cov = cov.data();
    q.initial_mode = r.initial_mode;
    q.policy.n_steps = r.policy_steps;
    q.policy.K = K.data();
    q.policy.k = k.data();
    q.policy.S = S.data();
    q.mc_samples = mc_samples;
    q.max_segments = max_segments;
    q.seed = uint64_t(r.seed);
    status = hgp_rollout(model, workspace, &q, &result, nullptr);
  }
  ~LibraryRollout() {
    hgp_workspace_free(workspace);
    hgp_model_free(model);
  }
  hgp_model* model = nullptr;
  hgp_workspace* workspace = nullptr;
  hgp_rollout_result result{};
  hgp_status status = HGP_ERR_IO;
  int n_x = 0;
  std::vector<double> memory, cov, K, k, S;
};

// True when the reply holds exactly the library's mixture, bit for bit.
inline bool same_bits(const hgpd::RolloutResponse& reply, const LibraryRollout& lib,
                      std::string* why) {
  const hgp_rollout_result& r = lib.result;
  if (reply.n_steps() != r.steps_written) {
    *why = "steps " + std::to_string(reply.n_steps()) + " vs " + std::to_string(r.steps_written);
    return false;
  }
  const size_t n = size_t(r.n_x);
  size_t c = 0;
  for (int t = 0; t < r.steps_written; ++t) {
    if (reply.n_components[size_t(t)] != r.n_components[t]) {
      *why = "components at step " + std::to_string(t);
      return false;
    }
    for (int k = 0; k < r.n_components[t]; ++k, ++c) {
      const size_t i = size_t(t) * size_t(r.capacity_segments) + size_t(k);
      if (reply.mode[c] != r.mode[i] ||
          std::memcmp(&reply.weight[c], &r.weight[i], sizeof(double)) != 0 ||
          std::memcmp(&reply.mean[c * n], &r.mean[i * n], n * sizeof(double)) != 0 ||
          std::memcmp(&reply.cov[c * n * n], &r.cov[i * n * n], n * n * sizeof(double)) != 0) {
        *why = "component " + std::to_string(k) + " of step " + std::to_string(t) + " differs";
        return false;
      }
    }
  }
  return true;
}

}  // namespace hgpd_test
