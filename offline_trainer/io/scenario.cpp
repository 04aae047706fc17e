// Scenario JSON reading, validation and writing (see scenario.hpp for the format).
#include "scenario.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "input_file.hpp"
#include "output_file.hpp"
#include "printable_text.hpp"

namespace hgp {

using json = nlohmann::json;

// ---- Accessors ---------------------------------------------------------------------------

Eigen::Map<const Eigen::VectorXd> Scenario::mean() const {
  return Eigen::Map<const Eigen::VectorXd>(x0_mean.data(), n_x);
}
Eigen::Map<const RowMajorMatrixXd> Scenario::cov() const {
  return Eigen::Map<const RowMajorMatrixXd>(x0_cov.data(), n_x, n_x);
}
static int policy_index(const Scenario& s, int t) { return s.policy_steps == 1 ? 0 : t; }
Eigen::Map<const RowMajorMatrixXd> Scenario::gain(int t) const {
  return Eigen::Map<const RowMajorMatrixXd>(
      K.data() + static_cast<size_t>(policy_index(*this, t)) * n_u * n_x, n_u, n_x);
}
Eigen::Map<const Eigen::VectorXd> Scenario::offset(int t) const {
  return Eigen::Map<const Eigen::VectorXd>(
      k.data() + static_cast<size_t>(policy_index(*this, t)) * n_u, n_u);
}
Eigen::Map<const RowMajorMatrixXd> Scenario::noise_cov(int t) const {
  return Eigen::Map<const RowMajorMatrixXd>(
      S.data() + static_cast<size_t>(policy_index(*this, t)) * n_u * n_u, n_u, n_u);
}

Scenario make_time_invariant_scenario(const Eigen::VectorXd& x0_mean,
                                      const Eigen::MatrixXd& x0_cov, int horizon, double dt,
                                      const Eigen::MatrixXd& K, const Eigen::VectorXd& k,
                                      const Eigen::MatrixXd& S) {
  auto flat = [](const Eigen::MatrixXd& m) {
    RowMajorMatrixXd r = m;
    return std::vector<double>(r.data(), r.data() + r.size());
  };
  Scenario s;
  s.n_x = static_cast<int>(x0_mean.size());
  s.n_u = static_cast<int>(K.rows());
  s.x0_mean.assign(x0_mean.data(), x0_mean.data() + x0_mean.size());
  s.x0_cov = flat(x0_cov);
  s.horizon = horizon;
  s.dt = dt;
  s.policy_steps = 1;
  s.K = flat(K);
  s.k.assign(k.data(), k.data() + k.size());
  s.S = flat(S);
  return s;
}

void fill_hgp_policy(const Scenario& scenario, hgp_policy* policy) {
  policy->n_steps = scenario.policy_steps;
  policy->K = scenario.K.data();
  policy->k = scenario.k.data();
  policy->S = scenario.S.data();
  policy->u_min = scenario.u_min.empty() ? nullptr : scenario.u_min.data();
  policy->u_max = scenario.u_max.empty() ? nullptr : scenario.u_max.data();
}

// ---- Value checks shared by the parser and validate_scenario ------------------------------

namespace {

std::string indexed(const std::string& field, size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

std::string format_double(double v);

// Finite and not absurdly large; `what` receives the reason.
bool check_number(double v, std::string* what) {
  if (!std::isfinite(v)) {
    *what = "is not finite";
    return false;
  }
  if (std::fabs(v) > kScenarioMaxMagnitude) {
    *what = "= " + format_double(v) + " is out of range (|value| > 1e12, kScenarioMaxMagnitude)";
    return false;
  }
  return true;
}

// A symmetric positive semi-definite n x n row-major matrix, up to rounding.
bool check_covariance(const double* a, int n, std::string* what) {
  Eigen::Map<const RowMajorMatrixXd> m(a, n, n);
  const double scale = m.cwiseAbs().maxCoeff();
  if (((m - m.transpose()).cwiseAbs().array() > 1e-12 * scale).any()) {
    *what = "is not symmetric";
    return false;
  }
  if (scale == 0.0) return true;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd(m), Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) {
    *what = "has no eigendecomposition";
    return false;
  }
  const double lambda_min = eig.eigenvalues().minCoeff();
  const double lambda_max = eig.eigenvalues().cwiseAbs().maxCoeff();
  if (lambda_min < -1e-10 * lambda_max) {
    *what = "is not positive semi-definite (smallest eigenvalue " + format_double(lambda_min) + ")";
    return false;
  }
  return true;
}

// The field name of a policy entry: "policy.K" when time-invariant, "policy.K[t]" otherwise.
std::string policy_entry(const char* name, bool is_list, size_t t) {
  std::string field = std::string("policy.") + name;
  return is_list ? indexed(field, t) : field;
}

// Shortest decimal text that reads back to the same double; always marked as floating point
// ("1.0", "-0.0", "1e+100") so that the JSON type survives a round trip.
std::string format_double(double v) {
  char buf[64];
  auto result = std::to_chars(buf, buf + sizeof(buf), v);
  std::string text(buf, result.ptr);
  if (std::isfinite(v) && text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

// ---- JSON parsing -----------------------------------------------------------------------

// Nesting depth of arrays: a number is 0, [1, 2] is 1, [[1]] is 2 (first elements decide).
int array_depth(const json& j) {
  int depth = 0;
  const json* p = &j;
  while (p->is_array()) {
    ++depth;
    if (p->empty()) break;
    p = &(*p)[0];
  }
  return depth;
}

class Parser {
 public:
  Parser(const std::string& source, std::string* error) : source_(source), error_(error) {}

  bool fail(const std::string& field, const std::string& what) {
    if (error_) *error_ = source_ + ": " + field + " " + what;
    return false;
  }

  bool number(const json& j, const std::string& field, double* out) {
    if (!j.is_number()) return fail(field, "is not a number");
    *out = j.get<double>();
    std::string what;
    if (!check_number(*out, &what)) return fail(field, what);
    return true;
  }

  // A list of numbers; length must be `expected` unless expected < 0.
  bool vector(const json& j, const std::string& field, int expected, std::vector<double>* out) {
    if (!j.is_array()) return fail(field, "is not a list of numbers");
    if (j.empty()) return fail(field, "is empty");
    if (expected >= 0 && static_cast<int>(j.size()) != expected)
      return fail(field, "has " + std::to_string(j.size()) + " entries, expected " +
                             std::to_string(expected));
    for (size_t i = 0; i < j.size(); ++i) {
      double v;
      if (!number(j[i], indexed(field, i), &v)) return false;
      out->push_back(v);
    }
    return true;
  }

  // A matrix as a list of rows, appended row-major to *out. rows/cols < 0 = any (then set).
  bool matrix(const json& j, const std::string& field, int* rows, int* cols,
              std::vector<double>* out) {
    if (!j.is_array() || j.empty() || !j[0].is_array())
      return fail(field, "is not a matrix (a non-empty list of rows)");
    if (*rows >= 0 && static_cast<int>(j.size()) != *rows)
      return fail(field, "has " + std::to_string(j.size()) + " rows, expected " +
                             std::to_string(*rows));
    *rows = static_cast<int>(j.size());
    for (size_t r = 0; r < j.size(); ++r) {
      const std::string row_field = indexed(field, r);
      if (!j[r].is_array()) return fail(row_field, "is not a list of numbers");
      if (*cols < 0) *cols = static_cast<int>(j[r].size());
      if (!vector(j[r], row_field, *cols, out)) return false;
    }
    return true;
  }

  // Every key of object j is in `allowed`, and every key in `required` is present.
  bool keys(const json& j, const std::string& field, const std::set<std::string>& allowed,
            const std::set<std::string>& required) {
    const std::string prefix = field.empty() ? "" : field + ".";
    if (!j.is_object()) return fail(field.empty() ? "top level" : field, "is not an object");
    for (const auto& item : j.items())
      if (!allowed.count(item.key()))
        return fail(printable_text(prefix + item.key()), "is not a known key");
    for (const auto& key : required)
      if (!j.contains(key)) return fail(prefix + key, "is missing");
    return true;
  }

  bool scenario(const json& root, Scenario* s) {
    if (!keys(root, "", {"x0_mean", "x0_cov", "horizon", "dt", "policy"},
              {"x0_mean", "x0_cov", "horizon", "dt", "policy"}))
      return false;

    if (!vector(root["x0_mean"], "x0_mean", -1, &s->x0_mean)) return false;
    s->n_x = static_cast<int>(s->x0_mean.size());
    int rows = s->n_x, cols = s->n_x;
    if (!matrix(root["x0_cov"], "x0_cov", &rows, &cols, &s->x0_cov)) return false;
    std::string what;
    if (!check_covariance(s->x0_cov.data(), s->n_x, &what)) return fail("x0_cov", what);

    const json& horizon = root["horizon"];
    const std::string horizon_range = "1.." + std::to_string(kMaxScenarioHorizon) + " (kMaxScenarioHorizon)";
    if (!horizon.is_number_integer())
      return fail("horizon", "is not an integer" + (horizon.is_number() ? ": " + horizon.dump() : std::string()) +
                                 " (must be in " + horizon_range + ")");
    // nlohmann stores non-negative integers unsigned, negative ones signed.
    if (!horizon.is_number_unsigned() || horizon.get<std::uint64_t>() == 0 ||
        horizon.get<std::uint64_t>() > std::uint64_t(kMaxScenarioHorizon))
      return fail("horizon", horizon.dump() + " outside " + horizon_range);
    s->horizon = horizon.get<int>();

    if (!number(root["dt"], "dt", &s->dt)) return false;
    if (!(s->dt > 0.0)) return fail("dt", "must be > 0");

    return policy(root["policy"], s);
  }

  // K, k, S: each one value or a list of one per step; see scenario.hpp.
  bool policy(const json& p, Scenario* s) {
    if (!keys(p, "policy", {"K", "k", "S", "u_min", "u_max"}, {"K", "k", "S"})) return false;

    // One value has this nesting depth; a list of them one more.
    struct Entry { const char* name; int depth; bool is_list; size_t steps; };
    Entry entries[3] = {{"K", 2, false, 1}, {"k", 1, false, 1}, {"S", 2, false, 1}};
    for (Entry& e : entries) {
      const json& j = p[e.name];
      const int depth = array_depth(j);
      if (depth == e.depth + 1) {
        e.is_list = true;
        e.steps = j.size();
      } else if (depth != e.depth) {
        return fail(std::string("policy.") + e.name,
                    e.depth == 2 ? "is neither a matrix (list of rows) nor a list of matrices"
                                 : "is neither a vector nor a list of vectors");
      }
    }
    size_t steps = 1;
    for (const Entry& e : entries) {
      if (!e.is_list) continue;
      if (steps != 1 && e.steps != steps)
        return fail(std::string("policy.") + e.name,
                    "has " + std::to_string(e.steps) + " steps, other policy lists have " +
                        std::to_string(steps));
      steps = e.steps;
    }
    if (steps != 1 && steps < static_cast<size_t>(s->horizon))
      return fail("policy", "has " + std::to_string(steps) + " steps, fewer than horizon " +
                                std::to_string(s->horizon));
    if (steps > static_cast<size_t>(std::numeric_limits<int>::max()))
      return fail("policy", "has too many steps");
    s->policy_steps = static_cast<int>(steps);

    // Parse each entry as written, then repeat time-invariant ones for every step.
    int n_u = -1;
    int n_x = s->n_x;
    std::vector<double> parsed[3];
    for (int which = 0; which < 3; ++which) {
      const Entry& e = entries[which];
      const json& j = p[e.name];
      const size_t count = e.is_list ? e.steps : 1;
      for (size_t t = 0; t < count; ++t) {
        const json& value = e.is_list ? j[t] : j;
        const std::string field = policy_entry(e.name, e.is_list, t);
        if (which == 0) {
          if (!matrix(value, field, &n_u, &n_x, &parsed[0])) return false;
        } else if (which == 1) {
          if (!vector(value, field, n_u, &parsed[1])) return false;
        } else {
          int rows = n_u, cols = n_u;
          const size_t begin = parsed[2].size();
          if (!matrix(value, field, &rows, &cols, &parsed[2])) return false;
          std::string what;
          if (!check_covariance(parsed[2].data() + begin, n_u, &what)) return fail(field, what);
        }
      }
    }
    s->n_u = n_u;
    std::vector<double>* targets[3] = {&s->K, &s->k, &s->S};
    for (int which = 0; which < 3; ++which) {
      if (entries[which].is_list || steps == 1) {
        *targets[which] = std::move(parsed[which]);
      } else {
        targets[which]->reserve(parsed[which].size() * steps);
        for (size_t t = 0; t < steps; ++t)
          targets[which]->insert(targets[which]->end(), parsed[which].begin(), parsed[which].end());
      }
    }

    if (p.contains("u_min") && !vector(p["u_min"], "policy.u_min", n_u, &s->u_min)) return false;
    if (p.contains("u_max") && !vector(p["u_max"], "policy.u_max", n_u, &s->u_max)) return false;
    if (!s->u_min.empty() && !s->u_max.empty())
      for (int i = 0; i < n_u; ++i)
        if (s->u_min[i] > s->u_max[i])
          return fail(indexed("policy.u_min", i), "is greater than policy.u_max[" +
                                                      std::to_string(i) + "]");
    return true;
  }

 private:
  std::string source_;
  std::string* error_;
};

}  // namespace

// ---- Public functions -------------------------------------------------------------------

bool validate_scenario(const Scenario& s, std::string* error) {
  auto fail = [&](const std::string& field, const std::string& what) {
    if (error) *error = "scenario: " + field + " " + what;
    return false;
  };
  if (s.n_x < 1) return fail("n_x", "must be >= 1");
  if (s.n_u < 1) return fail("n_u", "must be >= 1");
  if (s.horizon < 1 || s.horizon > kMaxScenarioHorizon)
    return fail("horizon", std::to_string(s.horizon) + " outside 1.." + std::to_string(kMaxScenarioHorizon) +
                               " (kMaxScenarioHorizon)");
  std::string what;
  if (!check_number(s.dt, &what)) return fail("dt", what);
  if (!(s.dt > 0.0)) return fail("dt", "must be > 0");
  if (s.policy_steps != 1 && s.policy_steps < s.horizon)
    return fail("policy", "has " + std::to_string(s.policy_steps) + " steps, fewer than horizon " +
                              std::to_string(s.horizon));

  const size_t nx = s.n_x, nu = s.n_u, steps = s.policy_steps;
  struct Array { const char* name; const std::vector<double>* data; size_t size; };
  const Array arrays[] = {{"x0_mean", &s.x0_mean, nx},          {"x0_cov", &s.x0_cov, nx * nx},
                          {"policy.K", &s.K, steps * nu * nx},   {"policy.k", &s.k, steps * nu},
                          {"policy.S", &s.S, steps * nu * nu}};
  for (const Array& a : arrays) {
    if (a.data->size() != a.size)
      return fail(a.name, "has " + std::to_string(a.data->size()) + " values, expected " +
                              std::to_string(a.size));
    for (size_t i = 0; i < a.size; ++i)
      if (!check_number((*a.data)[i], &what)) return fail(indexed(a.name, i), what);
  }
  for (const auto* bound : {&s.u_min, &s.u_max}) {
    const char* name = bound == &s.u_min ? "policy.u_min" : "policy.u_max";
    if (!bound->empty() && bound->size() != nu)
      return fail(name, "has " + std::to_string(bound->size()) + " values, expected " +
                            std::to_string(nu));
    for (size_t i = 0; i < bound->size(); ++i)
      if (!check_number((*bound)[i], &what)) return fail(indexed(name, i), what);
  }
  if (!s.u_min.empty() && !s.u_max.empty())
    for (size_t i = 0; i < nu; ++i)
      if (s.u_min[i] > s.u_max[i])
        return fail(indexed("policy.u_min", i),
                    "is greater than policy.u_max[" + std::to_string(i) + "]");

  if (!check_covariance(s.x0_cov.data(), s.n_x, &what)) return fail("x0_cov", what);
  for (size_t t = 0; t < steps; ++t)
    if (!check_covariance(s.S.data() + t * nu * nu, s.n_u, &what))
      return fail(policy_entry("S", steps > 1, t), what);
  return true;
}

bool parse_scenario(const std::string& text, const std::string& source, Scenario* out,
                    std::string* error) {
  *out = Scenario();
  // nlohmann keeps the last of duplicated keys silently; a callback catches them instead.
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  auto watch_keys = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      if (!open_objects.empty()) open_objects.pop_back();
    } else if (event == json::parse_event_t::key && !open_objects.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!open_objects.back().insert(key).second && duplicate.empty()) duplicate = key;
    }
    return true;
  };
  json root;
  try {
    root = json::parse(text, watch_keys);
  } catch (const json::exception& e) {
    // A number beyond the double range (1e400) is the out_of_range case: not finite.
    const bool overflow = dynamic_cast<const json::out_of_range*>(&e) != nullptr;
    std::string message = e.what();
    std::replace(message.begin(), message.end(), '\n', ' ');
    if (error)
      *error = source + (overflow ? ": a number is not finite as a double: " : ": invalid JSON: ") +
               message;
    return false;
  }
  if (!duplicate.empty()) {
    if (error) *error = source + ": key '" + printable_text(duplicate) + "' appears twice";
    return false;
  }
  Scenario parsed;
  Parser parser(source, error);
  if (!parser.scenario(root, &parsed)) return false;
  std::string what;
  if (!validate_scenario(parsed, &what)) {  // a safety net: the parser checks all of this
    if (error) *error = source + ": " + what;
    return false;
  }
  *out = std::move(parsed);
  return true;
}

bool read_scenario(const std::string& path, Scenario* out, std::string* error) {
  *out = Scenario();
  std::string text, message;
  if (!read_input_file(path, kMaxScenarioBytes, &text, &message)) {
    if (error) *error = message;
    return false;
  }
  return parse_scenario(text, path, out, error);
}

namespace {

std::string vector_text(const double* v, int n) {
  std::string text = "[";
  for (int i = 0; i < n; ++i) text += (i ? ", " : "") + format_double(v[i]);
  return text + "]";
}

// A matrix on one line: [[a, b], [c, d]].
std::string matrix_text(const double* m, int rows, int cols) {
  std::string text = "[";
  for (int r = 0; r < rows; ++r) text += (r ? ", " : "") + vector_text(m + r * cols, cols);
  return text + "]";
}

// One policy entry: a single value, or a list with one value per line.
std::string policy_text(const std::vector<double>& data, int steps, int rows, int cols,
                        bool is_matrix) {
  auto one = [&](int t) {
    const double* p = data.data() + static_cast<size_t>(t) * rows * cols;
    return is_matrix ? matrix_text(p, rows, cols) : vector_text(p, cols);
  };
  if (steps == 1) return one(0);
  std::string text = "[\n";
  for (int t = 0; t < steps; ++t) text += "      " + one(t) + (t + 1 < steps ? ",\n" : "\n");
  return text + "    ]";
}

}  // namespace

bool format_scenario(const Scenario& s, std::string* text, std::string* error) {
  if (!validate_scenario(s, error)) return false;
  std::string t = "{\n";
  t += "  \"x0_mean\": " + vector_text(s.x0_mean.data(), s.n_x) + ",\n";
  t += "  \"x0_cov\": [\n";
  for (int r = 0; r < s.n_x; ++r)
    t += "    " + vector_text(s.x0_cov.data() + r * s.n_x, s.n_x) + (r + 1 < s.n_x ? ",\n" : "\n");
  t += "  ],\n";
  t += "  \"horizon\": " + std::to_string(s.horizon) + ",\n";
  t += "  \"dt\": " + format_double(s.dt) + ",\n";
  t += "  \"policy\": {\n";
  t += "    \"K\": " + policy_text(s.K, s.policy_steps, s.n_u, s.n_x, true) + ",\n";
  t += "    \"k\": " + policy_text(s.k, s.policy_steps, 1, s.n_u, false) + ",\n";
  t += "    \"S\": " + policy_text(s.S, s.policy_steps, s.n_u, s.n_u, true);
  if (!s.u_min.empty()) t += ",\n    \"u_min\": " + vector_text(s.u_min.data(), s.n_u);
  if (!s.u_max.empty()) t += ",\n    \"u_max\": " + vector_text(s.u_max.data(), s.n_u);
  t += "\n  }\n}\n";
  *text = std::move(t);
  return true;
}

bool write_scenario(const std::string& path, const Scenario& scenario, std::string* error) {
  std::string text;
  if (!format_scenario(scenario, &text, error)) return false;
  std::string message;
  if (!write_output_file(path, text, &message)) {
    if (error) *error = message;
    return false;
  }
  return true;
}

}  // namespace hgp
