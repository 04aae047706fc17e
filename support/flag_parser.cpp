#include "flag_parser.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "printable_text.hpp"

namespace hgp {

FlagParser::FlagParser(int argc, char** argv, std::vector<std::string> switches) {
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--help" || word == "-h") {
      help_ = true;
      continue;
    }
    if (word.size() < 3 || word.compare(0, 2, "--") != 0) {
      positional_.push_back(word);
      continue;
    }
    Flag flag;
    const size_t equals = word.find('=');
    if (equals != std::string::npos) {
      flag.name = word.substr(2, equals - 2);
      flag.value = word.substr(equals + 1);
      flag.has_value = true;
    } else {
      flag.name = word.substr(2);
      bool is_switch = false;
      for (const std::string& s : switches) is_switch = is_switch || s == flag.name;
      // The next word is this flag's value unless it is itself a flag ("--kmax --quiet":
      // --kmax has no value, rather than the value "--quiet").
      const bool next_is_flag = i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) == 0 &&
                                std::strlen(argv[i + 1]) > 2;
      if (!is_switch && i + 1 < argc && !next_is_flag) {
        flag.value = argv[++i];
        flag.has_value = true;
      }
    }
    flags_.push_back(flag);
  }
}

FlagParser::Flag* FlagParser::find(const char* name) {
  Flag* found = nullptr;
  for (Flag& f : flags_)
    if (f.name == name) {
      f.used = true;
      found = &f;  // the last occurrence wins
    }
  return found;
}

bool FlagParser::get_string(const char* name, std::string* value) {
  Flag* f = find(name);
  if (!f) return true;
  if (!f->has_value || f->value.empty()) {
    error_ = std::string("--") + name + " needs a value";
    return false;
  }
  *value = f->value;
  return true;
}

bool FlagParser::get_strings(const char* name, std::vector<std::string>* values) {
  values->clear();
  for (Flag& f : flags_) {
    if (f.name != name) continue;
    f.used = true;
    if (!f.has_value || f.value.empty()) {
      error_ = std::string("--") + name + " needs a value";
      return false;
    }
    values->push_back(f.value);
  }
  return true;
}

bool FlagParser::get_switch(const char* name, bool* value) {
  Flag* f = find(name);
  if (!f) return true;
  if (f->has_value) {
    error_ = std::string("--") + name + " takes no value";
    return false;
  }
  *value = true;
  return true;
}

bool FlagParser::get_int(const char* name, int64_t low, int64_t high, int64_t* value) {
  Flag* f = find(name);
  if (!f) return true;
  errno = 0;
  char* end = nullptr;
  const long long v = f->has_value ? std::strtoll(f->value.c_str(), &end, 10) : 0;
  if (!f->has_value || f->value.empty() || *end != 0 || errno != 0 || v < low || v > high) {
    error_ = std::string("--") + name + " needs an integer in " + std::to_string(low) + ".." +
             std::to_string(high) + (f->has_value ? ", got '" + printable_text(f->value) + "'" : ", got none");
    return false;
  }
  *value = v;
  return true;
}

bool FlagParser::get_int(const char* name, int32_t low, int32_t high, int32_t* value) {
  int64_t v = *value;
  if (!get_int(name, int64_t(low), int64_t(high), &v)) return false;
  *value = int32_t(v);
  return true;
}

bool FlagParser::get_uint64(const char* name, uint64_t* value) {
  Flag* f = find(name);
  if (!f) return true;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = f->has_value ? std::strtoull(f->value.c_str(), &end, 0) : 0;
  if (!f->has_value || f->value.empty() || f->value[0] == '-' || *end != 0 || errno != 0) {
    error_ = std::string("--") + name + " needs an unsigned integer";
    return false;
  }
  *value = v;
  return true;
}

bool FlagParser::get_double(const char* name, double low, double high, double* value) {
  Flag* f = find(name);
  if (!f) return true;
  char* end = nullptr;
  const double v = f->has_value ? std::strtod(f->value.c_str(), &end) : NAN;
  if (!f->has_value || f->value.empty() || *end != 0 || !(v >= low && v <= high)) {
    char range[64];
    std::snprintf(range, sizeof(range), "[%g, %g]", low, high);
    error_ = std::string("--") + name + " needs a number in " + range;
    return false;
  }
  *value = v;
  return true;
}

std::vector<std::string> FlagParser::take_positional() {
  std::vector<std::string> words;
  words.swap(positional_);
  return words;
}

bool FlagParser::finish() {
  if (!error_.empty()) return false;
  for (const Flag& f : flags_)
    if (!f.used) {
      error_ = "unknown flag --" + f.name + " (see --help)";
      return false;
    }
  if (!positional_.empty()) {
    error_ = "unexpected argument '" + positional_.front() + "' (see --help)";
    return false;
  }
  return true;
}

}  // namespace hgp
