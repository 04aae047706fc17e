// flag_parser.hpp - strict "--name value" / "--name=value" command-line parsing shared by
// every hgp program: unknown flags, missing values and malformed numbers are errors with a
// one-line reason. Words that are not flags are positional arguments, which a program
// takes with take_positional (the rest are an error at finish).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hgp {

class FlagParser {
 public:
  // `switches` name the flags that take no value (e.g. {"quiet"}).
  FlagParser(int argc, char** argv, std::vector<std::string> switches = {});

  bool help_requested() const { return help_; }
  // The value of --name if given; each getter returns false with *error set on a bad value.
  bool get_string(const char* name, std::string* value);
  // Every value of a flag that may be given several times (--json A --json B), in order.
  bool get_strings(const char* name, std::vector<std::string>* values);
  bool get_switch(const char* name, bool* value);  // a flag from `switches`
  bool get_int(const char* name, int64_t low, int64_t high, int64_t* value);
  bool get_int(const char* name, int32_t low, int32_t high, int32_t* value);
  bool get_uint64(const char* name, uint64_t* value);
  bool get_double(const char* name, double low, double high, double* value);
  // The positional words in order; after this call finish() accepts them.
  std::vector<std::string> take_positional();
  // Call last: an error for every flag no getter asked about, and for positional words.
  bool finish();
  const std::string& error() const { return error_; }

 private:
  struct Flag {
    std::string name;
    std::string value;
    bool has_value = false;
    bool used = false;
  };
  Flag* find(const char* name);
  std::vector<Flag> flags_;
  std::vector<std::string> positional_;
  bool help_ = false;
  std::string error_;
};

}  // namespace hgp
