#include "response_reader.hpp"

#include "wire.hpp"

namespace hgpd {
namespace {

bool fail(std::string* error, const char* what) {
  *error = std::string("malformed response: ") + what;
  return false;
}

}  // namespace

bool peek_response_id(const uint8_t* data, size_t size, int64_t* request_id) {
  if (size < 24 || int64_t(load_be64(data)) != response_fingerprint()) return false;
  *request_id = int64_t(load_be64(data + 16));
  return true;
}

bool read_response(const uint8_t* data, size_t size, RolloutResponse* out, std::string* error) {
  *out = RolloutResponse();
  WireReader in(data, size);
  if (in.i64() != response_fingerprint() || in.failed())
    return fail(error, "fingerprint is not hgp.rollout_response_t");
  out->utime = in.i64();
  out->request_id = in.i64();
  out->sequence = in.i64();
  out->status = ResponseStatus(in.i16());
  const char* chars = nullptr;
  size_t length = 0;
  if (!in.string(kMaxMessageLength, &chars, &length)) return fail(error, "message");
  out->message.assign(chars, length);
  out->model_checksum = in.i64();
  if (!in.string(kMaxModelNameLength, &chars, &length)) return fail(error, "model name");
  out->model_name.assign(chars, length);
  out->queue_us = in.i64();
  out->compute_us = in.i64();
  out->mc_samples = in.i32();
  out->max_components = in.i32();
  out->mass_pruned = in.f64();
  out->mass_not_in_table = in.f64();
  out->n_x = in.i32();
  const int32_t n_steps = in.i32();
  const int32_t n_total = in.i32();
  if (in.failed()) return fail(error, "truncated header");
  const int32_t n = out->n_x;
  if (n < 0 || n > 4096 || n_steps < 0 || n_total < 0) return fail(error, "negative sizes");

  // Every array is bounds-checked against the bytes left before anything is resized.
  size_t off_counts = 0, off_mode = 0, off_weight = 0, off_mean = 0, off_cov = 0;
  const uint64_t total = uint64_t(n_total), nx = uint64_t(n);
  if (!in.array(uint64_t(n_steps), 4, &off_counts)) return fail(error, "n_components");
  if (!in.array(total, 4, &off_mode)) return fail(error, "mode");
  if (!in.array(total, 8, &off_weight)) return fail(error, "weight");
  if (!in.array(total * nx, 8, &off_mean)) return fail(error, "mean");
  const int32_t n_cov = in.i32();
  if (in.failed() || int64_t(n_cov) != int64_t(n) * (n + 1) / 2) return fail(error, "n_cov");
  if (!in.array(total * uint64_t(n_cov), 8, &off_cov)) return fail(error, "cov");
  out->daemon_id = in.i64();
  if (in.failed()) return fail(error, "daemon id");
  if (in.remaining() != 0) return fail(error, "trailing bytes");

  int64_t sum = 0;
  out->n_components.resize(size_t(n_steps));
  for (int32_t t = 0; t < n_steps; ++t) {
    out->n_components[t] = int32_t(load_be32(data + off_counts + 4 * size_t(t)));
    if (out->n_components[t] < 0) return fail(error, "negative component count");
    sum += out->n_components[t];
  }
  if (sum != n_total) return fail(error, "n_total is not the sum of n_components");
  out->mode.resize(total);
  out->weight.resize(total);
  out->mean.resize(total * nx);
  out->cov.resize(total * nx * nx);
  for (size_t c = 0; c < total; ++c) {
    out->mode[c] = int32_t(load_be32(data + off_mode + 4 * c));
    out->weight[c] = load_be_double(data + off_weight + 8 * c);
  }
  for (size_t i = 0; i < total * nx; ++i) out->mean[i] = load_be_double(data + off_mean + 8 * i);
  size_t p = off_cov;
  for (size_t c = 0; c < total; ++c) {
    double* cov = out->cov.data() + c * nx * nx;
    for (size_t i = 0; i < nx; ++i)
      for (size_t j = i; j < nx; ++j, p += 8) cov[i * nx + j] = cov[j * nx + i] = load_be_double(data + p);
  }
  return true;
}

}  // namespace hgpd
