// Trial CSV reader and writer (see trial_csv.hpp for the format).
#include "trial_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "input_file.hpp"
#include "output_file.hpp"
#include "printable_text.hpp"

namespace hgp {

int TrialSet::total_steps() const {
  int total = 0;
  for (const Trial& trial : trials) total += trial.steps();
  return total;
}

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(trim(line.substr(start)));
      return fields;
    }
    fields.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

bool parse_int64(std::string_view s, std::int64_t* value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && end == s.data() + s.size();
}

enum class NumberStatus { kOk, kNotANumber, kNotFinite };

NumberStatus parse_double(std::string_view s, double* value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return NumberStatus::kNotANumber;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  if (end != s.data() + s.size()) return NumberStatus::kNotANumber;
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports both overflow and underflow; subnormals must still round-trip, so
    // let strtod decide (the literal is known to be well formed, so the locale cannot matter
    // unless it uses a decimal comma, which the whole-field check above already excluded).
    const std::string copy(s);
    *value = std::strtod(copy.c_str(), nullptr);
  } else if (ec != std::errc()) {
    return NumberStatus::kNotANumber;
  }
  return std::isfinite(*value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

// Parses "<prefix><index>" with a canonical decimal index (no sign, no leading zeros).
bool parse_indexed_name(std::string_view name, char prefix, int* index) {
  if (name.size() < 2 || name[0] != prefix) return false;
  const std::string_view digits = name.substr(1);
  if (digits.size() > 1 && digits[0] == '0') return false;
  for (char c : digits)
    if (c < '0' || c > '9') return false;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), *index);
  return ec == std::errc() && end == digits.data() + digits.size();
}

std::string quoted(std::string_view s) { return "\"" + printable_text(s, 40) + "\""; }

// Builds "PATH:LINE:COL: message" errors.
class ErrorSink {
 public:
  explicit ErrorSink(std::string path, std::string* error) : path_(std::move(path)), error_(error) {}
  bool fail(long line, long column, const std::string& message) const {
    if (error_ != nullptr) {
      std::string where = path_;
      if (line > 0) where += ":" + std::to_string(line);
      if (column > 0) where += ":" + std::to_string(column);
      *error_ = where + ": " + message;
    }
    return false;
  }

 private:
  std::string path_;
  std::string* error_;
};

// The header's layout: column 0 trial, 1 t, then x, u, f blocks.
struct Header {
  int n_x = 0, n_u = 0, n_f = 0;
  std::vector<std::string> names;
  int columns() const { return 2 + n_x + n_u + n_f; }
};

bool parse_header(std::string_view line, const ErrorSink& sink, Header* header) {
  // Counted before anything is split or stored: a header of a million columns is refused
  // without a million strings.
  const size_t max_columns = 2 + size_t(HGP_MAX_STATE_DIM) + HGP_MAX_ACTION_DIM + kMaxFeatureColumns;
  const size_t column_count = size_t(std::count(line.begin(), line.end(), ',')) + 1;
  if (column_count > max_columns)
    return sink.fail(1, 0, "header has " + std::to_string(column_count) + " columns, more than the " +
                               std::to_string(max_columns) + " of trial, t, at most " +
                               std::to_string(HGP_MAX_STATE_DIM) + " x, " + std::to_string(HGP_MAX_ACTION_DIM) +
                               " u and " + std::to_string(kMaxFeatureColumns) + " f columns (hgp/model_limits.h)");
  const std::vector<std::string_view> fields = split_fields(line);
  for (std::string_view f : fields) header->names.emplace_back(f);
  if (fields.size() < 1 || fields[0] != "trial")
    return sink.fail(1, 1, "header must start with \"trial\", got " + quoted(fields[0]));
  if (fields.size() < 2 || fields[1] != "t")
    return sink.fail(1, 2, "second header column must be \"t\"" +
                               (fields.size() < 2 ? std::string(", header ends") : ", got " + quoted(fields[1])));
  // Blocks must come in the order x, u, f, each contiguous from index 0.
  const char block_order[3] = {'x', 'u', 'f'};
  int counts[3] = {0, 0, 0};
  int block = 0;
  for (size_t c = 2; c < fields.size(); ++c) {
    const long column = static_cast<long>(c) + 1;
    const std::string_view name = fields[c];
    int which = -1, index = -1;
    for (int b = 0; b < 3; ++b)
      if (parse_indexed_name(name, block_order[b], &index)) which = b;
    if (which < 0)
      return sink.fail(1, column, "unknown column name " + quoted(name) +
                                      " (expected trial,t,x0..,u0..[,f0..])");
    if (which < block || (which > block && counts[which] != 0))
      return sink.fail(1, column, "column " + quoted(name) + " out of order (blocks must be x, u, f)");
    block = which;
    if (index != counts[which])
      return sink.fail(1, column, "column " + quoted(name) + " where " +
                                      quoted(std::string(1, block_order[which]) + std::to_string(counts[which])) +
                                      " was expected (indices must run 0,1,2,... without gaps or repeats)");
    ++counts[which];
  }
  if (counts[0] == 0) return sink.fail(1, 0, "header has no x columns");
  if (counts[1] == 0) return sink.fail(1, 0, "header has no u columns");
  const int caps[3] = {HGP_MAX_STATE_DIM, HGP_MAX_ACTION_DIM, kMaxFeatureColumns};
  const char* cap_names[3] = {"HGP_MAX_STATE_DIM", "HGP_MAX_ACTION_DIM", "the feature limit"};
  for (int b = 0; b < 3; ++b)
    if (counts[b] > caps[b])
      return sink.fail(1, 0, "header has " + std::to_string(counts[b]) + " " + block_order[b] +
                                 " columns, more than " + std::to_string(caps[b]) + " (" + cap_names[b] +
                                 ", the largest model hgp loads)");
  header->n_x = counts[0];
  header->n_u = counts[1];
  header->n_f = counts[2];
  return true;
}

// Rows of the trial being read, kept row-major until the trial ends.
struct PendingTrial {
  std::int64_t id = 0;
  long first_line = 0;
  long last_line = 0;
  int steps = 0;
  std::vector<double> values;  // steps x (n_x + n_u + n_f), row-major
};

Trial finish_trial(const PendingTrial& pending, const Header& header) {
  const int width = header.n_x + header.n_u + header.n_f;
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> rows(
      pending.values.data(), pending.steps, width);
  Trial trial;
  trial.id = pending.id;
  trial.X = rows.leftCols(header.n_x);
  trial.U = rows.middleCols(header.n_x, header.n_u);
  trial.F = rows.rightCols(header.n_f);
  return trial;
}

}  // namespace

namespace {

// The reader proper, on any stream; `path` names it in messages.
bool read_trial_stream(std::istream& in, const std::string& path, TrialSet* out, std::string* error) {
  const ErrorSink sink(path, error);
  std::string line;
  long line_number = 0;
  if (!std::getline(in, line)) return sink.fail(0, 0, "empty file (no header)");
  ++line_number;
  if (line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // UTF-8 BOM
  if (trim(line).empty()) return sink.fail(1, 0, "empty header line");

  Header header;
  if (!parse_header(line, sink, &header)) return false;
  const int columns = header.columns();
  const int width = columns - 2;

  TrialSet set;
  set.n_x = header.n_x;
  set.n_u = header.n_u;
  set.n_f = header.n_f;

  std::unordered_map<std::int64_t, long> finished_trials;  // id -> last line of its block
  PendingTrial pending;
  bool have_pending = false;
  long blank_line = 0;  // a blank line is only allowed at the end of the file

  auto close_pending = [&]() -> bool {
    if (pending.steps < 2)
      return sink.fail(pending.last_line, 1,
                       "trial " + std::to_string(pending.id) + " has " + std::to_string(pending.steps) +
                           " step; at least 2 are required");
    finished_trials.emplace(pending.id, pending.last_line);
    set.trials.push_back(finish_trial(pending, header));
    return true;
  };

  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) {
      if (blank_line == 0) blank_line = line_number;
      continue;
    }
    if (blank_line != 0) return sink.fail(blank_line, 0, "blank line between data rows");

    const std::vector<std::string_view> fields = split_fields(line);
    if (static_cast<int>(fields.size()) < columns) {
      const int missing = static_cast<int>(fields.size());  // 0-based index of the first missing column
      return sink.fail(line_number, missing + 1,
                       "missing column " + quoted(header.names[missing]) + ": row has " +
                           std::to_string(fields.size()) + " fields, header has " + std::to_string(columns));
    }
    if (static_cast<int>(fields.size()) > columns)
      return sink.fail(line_number, columns + 1,
                       "extra column: row has " + std::to_string(fields.size()) + " fields, header has " +
                           std::to_string(columns));

    std::int64_t id = 0, t = 0;
    if (!parse_int64(fields[0], &id))
      return sink.fail(line_number, 1, "trial id must be an integer, got " + quoted(fields[0]));
    if (!parse_int64(fields[1], &t))
      return sink.fail(line_number, 2, "t must be an integer, got " + quoted(fields[1]));

    if (!have_pending || id != pending.id) {
      if (have_pending && !close_pending()) return false;
      const auto seen = finished_trials.find(id);
      if (seen != finished_trials.end())
        return sink.fail(line_number, 1,
                         "trial " + std::to_string(id) + " appears again after another trial (its rows ended at line " +
                             std::to_string(seen->second) + "); rows must be grouped by trial");
      pending = PendingTrial();
      pending.id = id;
      pending.first_line = line_number;
      pending.values.reserve(static_cast<size_t>(width) * 128);
      have_pending = true;
    }
    if (t != pending.steps)
      return sink.fail(line_number, 2,
                       "t = " + std::to_string(t) + " in trial " + std::to_string(id) + " where t = " +
                           std::to_string(pending.steps) + " was expected (t must run 0,1,2,... within a trial)");

    for (int c = 2; c < columns; ++c) {
      double value = 0.0;
      const NumberStatus status = parse_double(fields[c], &value);
      if (status == NumberStatus::kNotANumber)
        return sink.fail(line_number, c + 1,
                         "non-numeric value " + quoted(fields[c]) + " in column " + quoted(header.names[c]));
      if (status == NumberStatus::kNotFinite)
        return sink.fail(line_number, c + 1,
                         "NaN or Inf value " + quoted(fields[c]) + " in column " + quoted(header.names[c]));

      pending.values.push_back(value);
    }
    ++pending.steps;
    pending.last_line = line_number;
  }
  if (in.bad()) return sink.fail(line_number, 0, "read error");
  if (!have_pending) return sink.fail(0, 0, "no data rows after the header");
  if (!close_pending()) return false;

  *out = std::move(set);
  return true;
}

}  // namespace

bool read_trial_csv(const std::string& path, TrialSet* out, std::string* error) {
  *out = TrialSet();
  std::string text, message;
  if (!read_input_file(path, kMaxTrialCsvBytes, &text, &message)) {
    if (error) *error = message;
    return false;
  }
  std::istringstream in(std::move(text));
  return read_trial_stream(in, path, out, error);
}

bool read_trial_csv_text(const std::string& text, const std::string& name, TrialSet* out,
                         std::string* error) {
  *out = TrialSet();
  std::istringstream in(text);
  return read_trial_stream(in, name, out, error);
}

bool validate_trial_set(const TrialSet& set, std::string* error) {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (set.n_x < 1) return fail("trial set has n_x = " + std::to_string(set.n_x) + "; at least 1 is required");
  if (set.n_u < 1) return fail("trial set has n_u = " + std::to_string(set.n_u) + "; at least 1 is required");
  if (set.n_f < 0) return fail("trial set has negative n_f");
  if (set.trials.empty()) return fail("trial set has no trials");
  std::unordered_set<std::int64_t> ids;
  for (size_t i = 0; i < set.trials.size(); ++i) {
    const Trial& trial = set.trials[i];
    const std::string name = "trial " + std::to_string(trial.id) + " (index " + std::to_string(i) + ")";
    if (!ids.insert(trial.id).second) return fail(name + ": duplicate trial id");
    const Eigen::Index steps = trial.X.rows();
    if (steps < 2) return fail(name + ": " + std::to_string(steps) + " steps; at least 2 are required");
    if (trial.X.cols() != set.n_x || trial.U.rows() != steps || trial.U.cols() != set.n_u ||
        trial.F.rows() != (set.n_f > 0 ? steps : trial.F.rows()) || trial.F.cols() != set.n_f)
      return fail(name + ": matrix shapes X " + std::to_string(trial.X.rows()) + "x" + std::to_string(trial.X.cols()) +
                  ", U " + std::to_string(trial.U.rows()) + "x" + std::to_string(trial.U.cols()) + ", F " +
                  std::to_string(trial.F.rows()) + "x" + std::to_string(trial.F.cols()) + " do not match n_x = " +
                  std::to_string(set.n_x) + ", n_u = " + std::to_string(set.n_u) + ", n_f = " +
                  std::to_string(set.n_f));
    if (!trial.X.allFinite() || !trial.U.allFinite() || !trial.F.allFinite())
      return fail(name + ": contains NaN or Inf");
  }
  return true;
}

bool check_trainable_values(const TrialSet& set, std::string* error) {
  for (const Trial& trial : set.trials) {
    const std::pair<const Eigen::MatrixXd*, char> blocks[] = {{&trial.X, 'x'}, {&trial.U, 'u'}, {&trial.F, 'f'}};
    for (const auto& [m, block] : blocks)
      for (Eigen::Index t = 0; t < m->rows(); ++t)
        for (Eigen::Index c = 0; c < m->cols(); ++c)
          if (!(std::fabs((*m)(t, c)) <= kMaxTrainableValue)) {
            char line[192];
            std::snprintf(line, sizeof(line),
                          "trial %lld, t = %lld: %c%lld = %g outside [-1e12, 1e12] (kMaxTrainableValue)",
                          static_cast<long long>(trial.id), static_cast<long long>(t), block,
                          static_cast<long long>(c), (*m)(t, c));
            if (error != nullptr) *error = line;
            return false;
          }
  }
  return true;
}

bool write_trial_csv(const std::string& path, const TrialSet& set, std::string* error) {
  if (!validate_trial_set(set, error)) {
    if (error != nullptr) *error = path + ": not written: " + *error;
    return false;
  }
  std::string text = "trial,t";
  for (int i = 0; i < set.n_x; ++i) text += ",x" + std::to_string(i);
  for (int i = 0; i < set.n_u; ++i) text += ",u" + std::to_string(i);
  for (int i = 0; i < set.n_f; ++i) text += ",f" + std::to_string(i);
  text += '\n';
  char number[32];
  auto append = [&](double value) {
    std::snprintf(number, sizeof(number), ",%.17g", value);
    text += number;
  };
  for (const Trial& trial : set.trials) {
    for (int t = 0; t < trial.steps(); ++t) {
      text += std::to_string(trial.id) + "," + std::to_string(t);
      for (int i = 0; i < set.n_x; ++i) append(trial.X(t, i));
      for (int i = 0; i < set.n_u; ++i) append(trial.U(t, i));
      for (int i = 0; i < set.n_f; ++i) append(trial.F(t, i));
      text += '\n';
    }
  }
  std::string message;
  if (!write_output_file(path, text, &message)) {
    if (error != nullptr) *error = message;
    return false;
  }
  return true;
}

}  // namespace hgp
