#include "mixture_output.hpp"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "group_protocol.hpp"

namespace hgpd {
namespace {

void put_double(std::ostream& out, double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", v);
  out << text;
}

}  // namespace

void write_mixture_csv(const RolloutResponse& r, std::ostream& out) {
  const int n = r.n_x;
  out << "step,component,mode,weight";
  for (int i = 0; i < n; ++i) out << ",mean" << i;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) out << ",cov" << i << "_" << j;
  out << "\n";
  size_t c = 0;
  for (int t = 0; t < r.n_steps(); ++t)
    for (int k = 0; k < r.n_components[size_t(t)]; ++k, ++c) {
      out << t << "," << k << "," << r.mode[c] << ",";
      put_double(out, r.weight[c]);
      for (int i = 0; i < n; ++i) {
        out << ",";
        put_double(out, r.mean[c * size_t(n) + size_t(i)]);
      }
      for (int i = 0; i < n * n; ++i) {
        out << ",";
        put_double(out, r.cov[c * size_t(n * n) + size_t(i)]);
      }
      out << "\n";
    }
}

void write_mixture_json(const RolloutResponse& r, std::ostream& out) {
  using nlohmann::json;
  const size_t n = size_t(r.n_x);
  json steps = json::array();
  size_t c = 0;
  for (int t = 0; t < r.n_steps(); ++t) {
    json components = json::array();
    for (int k = 0; k < r.n_components[size_t(t)]; ++k, ++c) {
      json cov = json::array();
      for (size_t i = 0; i < n; ++i)
        cov.push_back(std::vector<double>(r.cov.begin() + long(c * n * n + i * n),
                                          r.cov.begin() + long(c * n * n + (i + 1) * n)));
      components.push_back({{"mode", r.mode[c]},
                            {"weight", r.weight[c]},
                            {"mean", std::vector<double>(r.mean.begin() + long(c * n),
                                                         r.mean.begin() + long((c + 1) * n))},
                            {"cov", cov}});
    }
    steps.push_back({{"t", t}, {"components", components}});
  }
  json doc = {{"request_id", r.request_id},
              {"sequence", r.sequence},
              {"daemon_id", format_daemon_id(r.daemon_id)},
              {"status", response_status_name(r.status)},
              {"message", r.message},
              {"model_name", r.model_name},
              {"model_checksum", r.model_checksum},
              {"compute_us", r.compute_us},
              {"queue_us", r.queue_us},
              {"mc_samples", r.mc_samples},
              {"max_components", r.max_components},
              {"mass_pruned", r.mass_pruned},
              {"mass_not_in_table", r.mass_not_in_table},
              {"n_x", r.n_x},
              {"steps", steps}};
  out << doc.dump() << "\n";
}

}  // namespace hgpd
