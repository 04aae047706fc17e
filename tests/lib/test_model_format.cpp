// Tests of the v1 model file format: round trip, and refusal of every kind of damage
// (truncation at each section boundary, a flipped byte in each section, bad header
// fields, sizes that would overflow, trailing bytes) with an error, never a crash.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "byte_order.hpp"
#include "crc32.hpp"
#include "hgp/hgp.h"
#include "hgp/model_limits.h"
#include "model_spec.hpp"
#include "model_internal.hpp"
#include "model_layout.hpp"
#include "synthetic_model.hpp"

namespace {

using hgp::GpSpec;
using hgp::ModelSpec;

GpSpec random_gp(int n_in, int n_out, int m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  GpSpec g;
  g.n_in = n_in;
  g.n_out = n_out;
  g.n_inducing = m;
  for (int d = 0; d < n_out; ++d) {
    g.output_mean.push_back(u(rng));
    g.signal_var.push_back(1 + u(rng) * 0.5);
    g.noise_var.push_back(1e-3 * (2 + u(rng)));
    for (int i = 0; i < n_in; ++i) g.lengthscale.push_back(1.5 + u(rng));
  }
  for (int k = 0; k < n_in * m * n_out; ++k) g.inducing.push_back(u(rng));
  for (int k = 0; k < m * n_out; ++k) g.weights.push_back(u(rng));
  // Lower-triangular factors with a positive diagonal.
  for (auto* factor : {&g.chol_kuu, &g.chol_b}) {
    factor->assign(size_t(m) * m * n_out, 0.0);
    for (int d = 0; d < n_out; ++d)
      for (int c = 0; c < m; ++c)
        for (int r = c; r < m; ++r) (*factor)[size_t(d) * m * m + size_t(c) * m + r] = r == c ? 1 + 0.1 * std::abs(u(rng)) : 0.05 * u(rng);
  }
  return g;
}

// A valid model: 3 modes, transitions 0->1, 1->2, 0->2, a 3-class guard.
ModelSpec make_model(uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  ModelSpec spec;
  spec.n_x = 2;
  spec.n_u = 1;
  spec.name = "format-test";
  spec.provenance = "tests/lib/test_model_format.cpp";
  spec.state_names = {"position", "velocity"};
  spec.action_names = {"force"};
  const int n_in = spec.n_x + spec.n_u;
  for (int i = 0; i < 3; ++i) spec.mode_gp.push_back(random_gp(n_in, spec.n_x, 5 + i, rng));
  spec.mode_points = {50, 20, 30};
  spec.initial_mode_prob = {1.0, 0.0, 0.0};
  for (auto [from, to] : {std::pair{0, 1}, {1, 2}, {0, 2}}) {
    hgp::TransitionSpec t;
    t.from = from;
    t.to = to;
    t.count = 4;
    t.reset = random_gp(n_in, spec.n_x, 3, rng);
    spec.transitions.push_back(t);
  }
  hgp::SvmSpec& g = spec.guard;
  g.n_in = n_in;
  g.n_class = 3;
  g.n_sv = 9;
  g.gamma = 0.5;
  g.input_mean = {0.1, -0.2, 0.3};
  g.input_std = {1.0, 2.0, 0.5};
  g.labels = {0, 1, 2};
  g.n_sv_per_class = {3, 4, 2};
  for (int k = 0; k < g.n_sv * n_in; ++k) g.support_vectors.push_back(u(rng));
  for (int k = 0; k < g.n_sv * (g.n_class - 1); ++k) g.sv_coef.push_back(u(rng));
  g.rho = {0.1, -0.2, 0.3};
  return spec;
}

std::vector<uint8_t> model_bytes(const ModelSpec& spec) {
  std::vector<uint8_t> bytes;
  std::string error;
  REQUIRE(hgp::write_model(spec, &bytes, &error));
  REQUIRE(error.empty());
  return bytes;
}

hgp_status load(const std::vector<uint8_t>& bytes, std::string* message = nullptr) {
  hgp_model* model = nullptr;
  char error[512] = {0};
  const hgp_status status = hgp_model_load_memory(bytes.data(), bytes.size(), &model, error, sizeof(error));
  if (status == HGP_OK) {
    REQUIRE(model != nullptr);
    hgp_model_free(model);
  } else {
    REQUIRE(model == nullptr);
    REQUIRE(std::strlen(error) > 0);  // every refusal says why
  }
  if (message) *message = error;
  return status;
}

struct Entry {
  uint32_t kind, index;
  uint64_t offset, bytes;
};
std::vector<Entry> section_table(const std::vector<uint8_t>& b) {
  std::vector<Entry> entries;
  const uint32_t n = hgp::load_le<uint32_t>(b.data() + 20);
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t* e = b.data() + 64 + 64 * i;
    entries.push_back({hgp::load_le<uint32_t>(e), hgp::load_le<uint32_t>(e + 4), hgp::load_le<uint64_t>(e + 8),
                       hgp::load_le<uint64_t>(e + 16)});
  }
  return entries;
}

// Recomputes every CRC, so a test can damage a field and reach the checks behind the CRCs.
void refresh_checksums(std::vector<uint8_t>* b) {
  const uint32_t n = hgp::load_le<uint32_t>(b->data() + 20);
  if (64 + 64 * uint64_t(n) > b->size()) return;
  for (uint32_t i = 0; i < n; ++i) {
    uint8_t* e = b->data() + 64 + 64 * i;
    const uint64_t offset = hgp::load_le<uint64_t>(e + 8), bytes = hgp::load_le<uint64_t>(e + 16);
    if (offset <= b->size() && bytes <= b->size() - offset) hgp::store_le<uint32_t>(e + 24, hgp::crc32(b->data() + offset, bytes));
  }
  hgp::store_le<uint32_t>(b->data() + 32, hgp::crc32(b->data() + 64, 64 * size_t(n)));
  hgp::store_le<uint32_t>(b->data() + 36, hgp::crc32(b->data(), 36));
}

}  // namespace

TEST_CASE("a written model loads back with every field intact", "[lib][format]") {
  const ModelSpec spec = make_model();
  const std::vector<uint8_t> bytes = model_bytes(spec);
  REQUIRE(bytes.size() % 64 == 0);
  hgp_model* model = nullptr;
  char error[256];
  REQUIRE(hgp_model_load_memory(bytes.data(), bytes.size(), &model, error, sizeof(error)) == HGP_OK);
  const hgp::ModelView& v = model->view;
  CHECK(v.n_x == 2);
  CHECK(v.n_u == 1);
  CHECK(v.n_modes == 3);
  CHECK(v.n_transitions == 3);
  CHECK(std::string(v.name) == "format-test");
  CHECK(std::string(v.state_names) == "position\nvelocity");
  CHECK(v.checksum == hgp::crc32(bytes.data(), bytes.size()));
  CHECK(v.max_inducing == 7);
  for (int i = 0; i < 3; ++i) {
    const GpSpec& g = spec.mode_gp[size_t(i)];
    const hgp::GpView& gv = v.mode_gp[i];
    REQUIRE(gv.n_inducing == g.n_inducing);
    CHECK(reinterpret_cast<uintptr_t>(gv.chol_b) % 64 == 0);
    CHECK(std::memcmp(gv.chol_b, g.chol_b.data(), g.chol_b.size() * sizeof(double)) == 0);
    CHECK(std::memcmp(gv.inducing, g.inducing.data(), g.inducing.size() * sizeof(double)) == 0);
    CHECK(gv.output_mean[1] == g.output_mean[1]);
  }
  CHECK(std::memcmp(v.reset_gp[2].weights, spec.transitions[2].reset.weights.data(),
                    spec.transitions[2].reset.weights.size() * sizeof(double)) == 0);
  CHECK(v.transition_index[0 * 3 + 1] == 0);
  CHECK(v.transition_index[1 * 3 + 2] == 1);
  CHECK(v.transition_index[0 * 3 + 2] == 2);
  CHECK(v.transition_index[2 * 3 + 0] == -1);
  CHECK(v.guard.gamma == 0.5);
  CHECK(v.guard.sv_start[2] == 7);
  CHECK(v.guard.rho[2] == 0.3);
  CHECK(v.guard.sv_coef[17] == spec.guard.sv_coef[17]);
  hgp_model_info info;
  REQUIRE(hgp_model_get_info(model, &info) == HGP_OK);
  CHECK(info.guard_support_vectors == 9);
  CHECK(info.file_bytes == bytes.size());
  int32_t from, to, count;
  REQUIRE(hgp_model_transition(model, 1, &from, &to, &count) == HGP_OK);
  CHECK((from == 1 && to == 2 && count == 4));
  CHECK(hgp_model_transition(model, 3, &from, &to, &count) == HGP_ERR_BAD_REQUEST);
  // The operating point of mode 1: mean and variance of its first output's inducing inputs.
  const hgp::GpSpec& gp = spec.mode_gp[1];
  double mean[3], var[3];
  REQUIRE(hgp_model_operating_point(model, 1, mean, var) == HGP_OK);
  for (int i = 0; i < 3; ++i) {
    double sum = 0, squares = 0;
    for (int j = 0; j < gp.n_inducing; ++j) sum += gp.inducing[size_t(j) * 3 + i];
    const double mu = sum / gp.n_inducing;
    for (int j = 0; j < gp.n_inducing; ++j) squares += std::pow(gp.inducing[size_t(j) * 3 + i] - mu, 2);
    CHECK(mean[i] == Approx(mu).margin(1e-15));
    CHECK(var[i] == Approx(squares / (gp.n_inducing - 1)).margin(1e-15));
  }
  CHECK(hgp_model_operating_point(model, 3, mean, var) == HGP_ERR_BAD_REQUEST);
  double prior = -1;
  REQUIRE(hgp_model_initial_probability(model, 0, &prior) == HGP_OK);
  CHECK(prior == 1.0);
  REQUIRE(hgp_model_initial_probability(model, 2, &prior) == HGP_OK);
  CHECK(prior == 0.0);
  CHECK(hgp_model_initial_probability(model, 3, &prior) == HGP_ERR_BAD_REQUEST);
  CHECK(hgp_model_operating_point(model, -1, mean, var) == HGP_ERR_BAD_REQUEST);
  CHECK(hgp_model_operating_point(model, 0, nullptr, var) == HGP_ERR_NULL_ARGUMENT);
  hgp_model_free(model);
}

TEST_CASE("the same spec always writes the same bytes", "[lib][format]") {
  CHECK(model_bytes(make_model(3)) == model_bytes(make_model(3)));
  CHECK(model_bytes(make_model(3)) != model_bytes(make_model(4)));
}

TEST_CASE("save_model and hgp_model_load_file round-trip through a file", "[lib][format]") {
  const std::string path = "test_model_format_roundtrip.hgpm";
  std::string error;
  REQUIRE(hgp::save_model(make_model(), path, &error));
  hgp_model* model = nullptr;
  char message[256];
  REQUIRE(hgp_model_load_file(path.c_str(), &model, message, sizeof(message)) == HGP_OK);
  hgp_model_free(model);
  std::remove(path.c_str());
  CHECK(hgp_model_load_file("/nonexistent/model.hgpm", &model, message, sizeof(message)) == HGP_ERR_IO);
  CHECK(std::string(message).find("/nonexistent/model.hgpm") != std::string::npos);
}

TEST_CASE("a model truncated anywhere is refused", "[lib][format]") {
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  std::vector<size_t> cuts = {0, 1, 8, 63, 64, 100, bytes.size() - 1};
  for (const Entry& e : section_table(bytes)) {
    cuts.push_back(e.offset);           // at the section's start
    cuts.push_back(e.offset + 64);      // after its dims head
    cuts.push_back(e.offset + e.bytes / 2);
    cuts.push_back(e.offset + e.bytes - 1);
  }
  for (size_t cut : cuts) {
    INFO("truncated to " << cut << " bytes");
    std::vector<uint8_t> truncated(bytes.begin(), bytes.begin() + long(cut));
    const hgp_status status = load(truncated);
    CHECK((status == HGP_ERR_TRUNCATED));
  }
}

TEST_CASE("one flipped byte in any section, the header or the table is refused", "[lib][format]") {
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  for (const Entry& e : section_table(bytes)) {
    for (uint64_t at : {e.offset, e.offset + 70, e.offset + e.bytes / 2, e.offset + e.bytes - 1}) {
      std::vector<uint8_t> damaged = bytes;
      damaged[at] ^= 0x10;
      std::string message;
      INFO("kind " << e.kind << " index " << e.index << " byte " << at);
      CHECK(load(damaged, &message) == HGP_ERR_CHECKSUM);
      CHECK(message.find("checksum") != std::string::npos);
    }
  }
  // Every byte of header and table, and the padding behind the table.
  const size_t table_end = 64 + 64 * section_table(bytes).size();
  for (size_t at = 0; at < section_table(bytes)[0].offset; ++at) {
    std::vector<uint8_t> damaged = bytes;
    damaged[at] ^= 0x01;
    INFO("byte " << at << " (table ends at " << table_end << ")");
    CHECK(load(damaged) != HGP_OK);
  }
}

TEST_CASE("bad magic, version, byte order and scalar size are named", "[lib][format]") {
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  auto damaged_header = [&](size_t at, uint32_t value) {
    std::vector<uint8_t> b = bytes;
    hgp::store_le<uint32_t>(b.data() + at, value);
    hgp::store_le<uint32_t>(b.data() + 36, hgp::crc32(b.data(), 36));
    return b;
  };
  std::vector<uint8_t> magic = bytes;
  magic[0] = 'X';
  CHECK(load(magic) == HGP_ERR_BAD_MAGIC);
  CHECK(load(damaged_header(8, 2)) == HGP_ERR_BAD_VERSION);
  std::string message;
  CHECK(load(damaged_header(12, 0x04030201u), &message) == HGP_ERR_BAD_ENDIANNESS);
  CHECK(message.find("byte order") != std::string::npos);
  CHECK(load(damaged_header(16, 4)) == HGP_ERR_BAD_SCALAR_SIZE);
  std::vector<uint8_t> longer = bytes;
  longer.resize(bytes.size() + 64, 0);
  CHECK(load(longer) == HGP_ERR_BAD_LAYOUT);
}

TEST_CASE("dims that would overflow or disagree are refused behind valid checksums", "[lib][format]") {
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  for (const Entry& e : section_table(bytes)) {
    for (int dim = 0; dim < 3; ++dim) {
      for (int32_t value : {-1, 0, 1 << 30, 0x7fffffff, 5}) {
        std::vector<uint8_t> b = bytes;
        hgp::store_le<int32_t>(b.data() + e.offset + 4 * dim, value);
        if (b == bytes) continue;
        refresh_checksums(&b);
        INFO("kind " << e.kind << " dim " << dim << " = " << value);
        const hgp_status status = load(b);
        CHECK(status != HGP_OK);
      }
    }
  }
  // A section offset pointing past the end, and a section size that wraps.
  for (uint64_t value : {~uint64_t(0) - 63, uint64_t(1) << 62}) {
    for (int field : {8, 16}) {
      std::vector<uint8_t> b = bytes;
      hgp::store_le<uint64_t>(b.data() + 64 + 64 * 2 + field, value);
      refresh_checksums(&b);
      CHECK(load(b) != HGP_OK);
    }
  }
}

TEST_CASE("references to modes that do not exist and non-finite values are refused", "[lib][format]") {
  SECTION("transition to a missing mode") {
    ModelSpec spec = make_model();
    spec.transitions[0].to = 5;
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error.find("transition 0") != std::string::npos);
  }
  SECTION("duplicate transition") {
    ModelSpec spec = make_model();
    spec.transitions[2].from = 1;
    spec.transitions[2].to = 2;
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error.find("duplicates") != std::string::npos);
  }
  SECTION("guard label that is not a mode") {
    ModelSpec spec = make_model();
    spec.guard.labels[1] = 3;
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error.find("guard") != std::string::npos);
  }
  SECTION("NaN in a GP") {
    ModelSpec spec = make_model();
    spec.mode_gp[1].weights[2] = std::nan("");
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error == "mode GP 1: weights[2] is not finite");
  }
  SECTION("array of the wrong size") {
    ModelSpec spec = make_model();
    spec.transitions[1].reset.chol_kuu.pop_back();
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error.find("reset GP 1: chol_kuu") == 0);
  }
  SECTION("GP of the wrong input dimension") {
    ModelSpec spec = make_model();
    std::mt19937_64 rng(1);
    spec.mode_gp[0] = random_gp(2, 2, 4, rng);
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
    CHECK(error.find("mode GP 0") == 0);
  }
  SECTION("initial probabilities that do not sum to one") {
    ModelSpec spec = make_model();
    spec.initial_mode_prob = {0.5, 0.2, 0.2};
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(hgp::write_model(spec, &bytes, &error));
  }
}

TEST_CASE("a single-class guard without support vectors is valid", "[lib][format]") {
  ModelSpec spec = make_model();
  spec.guard.n_class = 1;
  spec.guard.n_sv = 0;
  spec.guard.labels = {1};
  spec.guard.n_sv_per_class = {0};
  spec.guard.support_vectors.clear();
  spec.guard.sv_coef.clear();
  spec.guard.rho.clear();
  CHECK(load(model_bytes(spec)) == HGP_OK);
}

TEST_CASE("random damage never crashes the loader", "[lib][format]") {
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  std::mt19937_64 rng(12345);
  int refused = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> b = bytes;
    const int flips = 1 + int(rng() % 4);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] = uint8_t(rng());
    if (trial % 2) refresh_checksums(&b);  // half of them get past the CRCs
    if (b == bytes) continue;
    refused += load(b) != HGP_OK;
  }
  // Damage behind refreshed CRCs can land in a value that is still valid (a weight), so
  // not every trial must be refused; every CRC-protected one must.
  CHECK(refused >= 1000);
}

TEST_CASE("status messages cover every code", "[lib][format]") {
  for (int s = 0; s < HGP_STATUS_COUNT; ++s) CHECK(std::strlen(hgp_status_message(hgp_status(s))) > 0);
  CHECK(std::string(hgp_status_message(hgp_status(-1))) == "unknown status");
  CHECK(std::string(hgp_status_message(HGP_STATUS_COUNT)) == "unknown status");
}

// ---- Issue 16: inputs that are not model files, and dims beyond what hgp serves ----

TEST_CASE("a model path that is a device or a FIFO is refused at once, never read", "[lib][format]") {
  hgp_model* model = nullptr;
  char message[512] = {0};
  // 47f312b read /dev/zero until std::bad_alloc.
  CHECK(hgp_model_load_file("/dev/zero", &model, message, sizeof(message)) == HGP_ERR_IO);
  CHECK_THAT(std::string(message), Catch::Contains("/dev/zero: is a character device, not a regular file"));
  CHECK(model == nullptr);
  // 47f312b blocked in open() until a writer came.
  const std::string fifo = "test_model_format_fifo.hgpm";
  std::remove(fifo.c_str());
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(hgp_model_load_file(fifo.c_str(), &model, message, sizeof(message)) == HGP_ERR_IO);
  CHECK_THAT(std::string(message), Catch::Contains("is a FIFO"));
  std::remove(fifo.c_str());
}

TEST_CASE("the header's size must match the file's before the rest is read", "[lib][format]") {
  std::vector<uint8_t> bytes = model_bytes(make_model());
  const std::string path = "test_model_format_size.hgpm";
  auto load_path = [&](const std::vector<uint8_t>& b, std::string* message) {
    FILE* f = std::fopen(path.c_str(), "wb");
    REQUIRE(f);
    std::fwrite(b.data(), 1, b.size(), f);
    std::fclose(f);
    hgp_model* model = nullptr;
    char text[512] = {0};
    const hgp_status status = hgp_model_load_file(path.c_str(), &model, text, sizeof(text));
    hgp_model_free(model);
    *message = text;
    return status;
  };
  std::string message;
  std::vector<uint8_t> longer = bytes;
  longer.resize(bytes.size() + 64, 0);
  CHECK(load_path(longer, &message) == HGP_ERR_BAD_LAYOUT);
  CHECK_THAT(message, Catch::Contains("64 extra bytes"));
  // A header claiming more than the largest model is refused on the header alone.
  std::vector<uint8_t> huge = bytes;
  hgp::store_le<uint64_t>(huge.data() + 24, uint64_t(HGP_MAX_MODEL_BYTES) + 64);
  refresh_checksums(&huge);
  CHECK(load_path(huge, &message) == HGP_ERR_BAD_LAYOUT);
  CHECK_THAT(message, Catch::Contains("over the largest model of 1073741824 (HGP_MAX_MODEL_BYTES)"));
  std::remove(path.c_str());
}

TEST_CASE("state and action dimensions over the caps are refused by the metadata, with the caps", "[lib][format]") {
  // The n_u 4096 (13 minutes of calibration in hgpd) and n_x 1000 (std::bad_alloc),
  // behind valid checksums: refused on the metadata, before any other section is looked at.
  const std::vector<uint8_t> bytes = model_bytes(make_model());
  const Entry metadata = section_table(bytes)[0];
  REQUIRE(metadata.kind == 1);
  for (auto [dim, value, expected] : {std::tuple{1, 4096, "metadata: n_u = 4096 outside [1, 32]"},
                                      std::tuple{0, 1000, "metadata: n_x = 1000 outside [1, 64]"},
                                      std::tuple{1, 33, "metadata: n_u = 33 outside [1, 32]"}}) {
    std::vector<uint8_t> b = bytes;
    hgp::store_le<int32_t>(b.data() + metadata.offset + 4 * dim, value);
    refresh_checksums(&b);
    std::string message;
    CHECK(load(b, &message) == HGP_ERR_BAD_LAYOUT);
    CHECK_THAT(message, Catch::Contains(expected));
  }
  // The writer refuses them too, before it builds any section.
  ModelSpec spec = make_model();
  spec.n_u = HGP_MAX_ACTION_DIM + 1;
  std::vector<uint8_t> out;
  std::string error;
  CHECK_FALSE(hgp::write_model(spec, &out, &error));
  CHECK_THAT(error, Catch::Contains("n_u = 33 outside [1, 32]"));
}

TEST_CASE("state and action names are none or one per dimension", "[lib][format]") {
  ModelSpec spec = make_model();
  std::vector<uint8_t> out;
  std::string error;
  spec.state_names = {"position"};  // n_x is 2
  CHECK_FALSE(hgp::write_model(spec, &out, &error));
  CHECK_THAT(error, Catch::Contains("metadata: 1 state names for 2 dimensions"));
  spec.state_names = {"position", ""};
  CHECK_FALSE(hgp::write_model(spec, &out, &error));
  CHECK_THAT(error, Catch::Contains("an empty state name"));
  spec.state_names = {};
  spec.action_names = {"force", "torque"};
  CHECK_FALSE(hgp::write_model(spec, &out, &error));
  CHECK_THAT(error, Catch::Contains("2 action names for 1 dimensions"));
  spec.action_names = {};
  CHECK(hgp::write_model(spec, &out, &error));  // no names at all is allowed
}

TEST_CASE("a model with many transitions finds every section once", "[lib][format]") {
  // 12 modes, every ordered pair a transition: 3 + 12 + 132 sections, each found exactly once
  // through the table's index, and a duplicated entry still named.
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 1, sizes.n_u = 1, sizes.n_modes = 12, sizes.n_transitions = 0, sizes.n_inducing = 2, sizes.n_sv = 24;
  ModelSpec spec = hgp_test::synthetic_model(sizes, 5);
  std::mt19937_64 rng(9);
  for (int from = 0; from < sizes.n_modes; ++from)
    for (int to = 0; to < sizes.n_modes; ++to) {
      if (from == to) continue;
      hgp::TransitionSpec t;
      t.from = from;
      t.to = to;
      t.count = 3;
      t.reset = random_gp(2, 1, 2, rng);
      spec.transitions.push_back(t);
    }
  const std::vector<uint8_t> bytes = model_bytes(spec);
  REQUIRE(section_table(bytes).size() == 3 + 12 + 132);
  CHECK(load(bytes) == HGP_OK);
  // Entry 20 made a copy of entry 21's kind and index: one is missing, one appears twice.
  std::vector<uint8_t> b = bytes;
  std::memcpy(b.data() + 64 + 64 * 20, b.data() + 64 + 64 * 21, 8);
  refresh_checksums(&b);
  std::string message;
  CHECK(load(b, &message) == HGP_ERR_BAD_LAYOUT);
  CHECK_THAT(message, Catch::Contains("missing") || Catch::Contains("appears 2 times"));
}
