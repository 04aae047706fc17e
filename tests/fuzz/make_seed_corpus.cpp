// make_seed_corpus - writes the seed inputs of fuzz_request_validator and fuzz_lcm_frames
// into tests/fuzz/corpus/ (valid and invalid requests, single and batch, version 2 and 1,
// LC02/LC03 datagram sequences).
// The model and CSV seeds are written by hgpd_test_fixture and by hand (see README.md).
// usage: make_seed_corpus CORPUS_DIR
#include <cstdio>
#include <string>
#include <vector>

#include "batch_test_support.hpp"
#include "daemon_test_support.hpp"
#include "wire.hpp"

namespace {

void write(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) { std::perror(path.c_str()); std::exit(1); }
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
}

std::vector<uint8_t> be32(uint32_t v) { return {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)}; }
void append(std::vector<uint8_t>& a, const std::vector<uint8_t>& b) { a.insert(a.end(), b.begin(), b.end()); }

// One record of fuzz_lcm_frames: sender, 16-bit length, datagram.
void record(std::vector<uint8_t>& out, uint8_t sender, const std::vector<uint8_t>& datagram) {
  out.push_back(sender);
  out.push_back(uint8_t(datagram.size() >> 8));
  out.push_back(uint8_t(datagram.size()));
  append(out, datagram);
}
std::vector<uint8_t> short_message(uint32_t seq, const std::string& channel, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> d = be32(0x4c433032);
  append(d, be32(seq));
  d.insert(d.end(), channel.begin(), channel.end());
  d.push_back(0);
  append(d, payload);
  return d;
}
std::vector<std::vector<uint8_t>> fragments(uint32_t seq, const std::string& channel,
                                            const std::vector<uint8_t>& payload, size_t per) {
  std::vector<std::vector<uint8_t>> out;
  const size_t first = per - channel.size() - 1;
  const size_t n = payload.size() <= first ? 1 : 1 + (payload.size() - first + per - 1) / per;
  size_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    std::vector<uint8_t> d = be32(0x4c433033);
    append(d, be32(seq));
    append(d, be32(uint32_t(payload.size())));
    append(d, be32(uint32_t(offset)));
    d.push_back(uint8_t(i >> 8)); d.push_back(uint8_t(i));
    d.push_back(uint8_t(n >> 8)); d.push_back(uint8_t(n));
    size_t take = i == 0 ? first : per;
    if (i == 0) { d.insert(d.end(), channel.begin(), channel.end()); d.push_back(0); }
    if (take > payload.size() - offset) take = payload.size() - offset;
    d.insert(d.end(), payload.begin() + long(offset), payload.begin() + long(offset + take));
    offset += take;
    out.push_back(d);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) { std::fprintf(stderr, "usage: make_seed_corpus CORPUS_DIR\n"); return 2; }
  const std::string dir = argv[1];
  const std::string v = dir + "/fuzz_request_validator/", f = dir + "/fuzz_lcm_frames/";
  hgp::rollout_request_t r = hgpd_test::good_request(2, 1, 10);
  const std::vector<uint8_t> good = hgpd_test::encode(r);
  write(v + "good", good);
  hgp::rollout_request_t b = r;
  b.n_u_bounds = 1; b.u_min = {-1}; b.u_max = {1}; b.mc_samples = 16; b.max_components = 2; b.deadline_us = 5000;
  write(v + "good_bounds", hgpd_test::encode(b));
  hgp::rollout_request_t tv = r;
  tv.policy_steps = 10;
  tv.K.assign(10, r.K[0]); tv.k.assign(10, r.k[0]); tv.S.assign(10, r.S[0]);
  const std::vector<uint8_t> time_varying = hgpd_test::encode(tv);
  write(v + "good_time_varying", time_varying);
  write(v + "truncated", std::vector<uint8_t>(good.begin(), good.begin() + long(good.size() / 2)));
  std::vector<uint8_t> fp = good; fp[3] ^= 0x55; write(v + "bad_fingerprint", fp);
  std::vector<uint8_t> ps = good;
  const size_t policy_steps_at = 8 + 8 + 8 + 4 + r.reply_channel.size() + 1 + 12 + 8 * 6 + 4;
  hgpd::store_be32(ps.data() + policy_steps_at, 0xffffffffu); write(v + "policy_steps_minus1", ps);
  hgp::rollout_request_t nan = r; nan.x0_cov[0][1] = 0.0 / 0.0; write(v + "nan_cov", hgpd_test::encode(nan));
  hgp::rollout_batch_request_t batch = hgpd_test::batch_request(3, 10, hgp::rollout_batch_request_t::REPLY_COST);
  batch.propagation = hgp::rollout_batch_request_t::PROPAGATE_LINEARISED;
  write(v + "batch_linearised", hgpd_test::wire_of(batch));
  write(v + "batch_version_1", hgpd_test::wire_of(hgpd_test::as_version_1(batch)));
  batch.propagation = 3;
  write(v + "batch_bad_propagation", hgpd_test::wire_of(batch));

  const std::string ch = "HGP_ROLLOUT_REQUEST";
  std::vector<uint8_t> seq;
  record(seq, 0, short_message(1, ch, good));
  write(f + "short_good", seq);
  seq.clear();
  for (const auto& d : fragments(7, ch, time_varying, 200)) record(seq, 1, d);
  write(f + "fragmented_good", seq);
  seq.clear();
  auto fr = fragments(8, ch, time_varying, 300);
  record(seq, 2, fr[1]); record(seq, 2, fr[0]); record(seq, 3, short_message(2, "OTHER", good));
  for (size_t i = 1; i < fr.size(); ++i) record(seq, 2, fr[i]);
  write(f + "reordered_and_other_channel", seq);
  seq.clear();  // the LCM 1.3.1 crash pair
  std::vector<uint8_t> crash = be32(0x4c433033);
  append(crash, be32(4242)); append(crash, be32(1000)); append(crash, be32(uint32_t(12 + ch.size() + 1)));
  crash.push_back(0); crash.push_back(0); crash.push_back(0); crash.push_back(2);
  crash.insert(crash.end(), ch.begin(), ch.end()); crash.push_back(0);
  for (int i = 0; i < 6; ++i) crash.push_back(0xab);
  record(seq, 0, crash);
  std::vector<uint8_t> tail = be32(0x4c433033); append(tail, be32(4242));
  record(seq, 0, tail);
  write(f + "lcm131_crash_pair", seq);
  return 0;
}
