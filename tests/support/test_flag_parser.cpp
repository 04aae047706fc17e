// The shared flag parser (support/flag_parser.cpp).
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "flag_parser.hpp"

namespace {

hgp::FlagParser parse(std::vector<std::string> words, std::vector<std::string> switches = {}) {
  static std::vector<std::string> storage;
  storage = std::move(words);
  static std::vector<char*> argv;
  argv.clear();
  for (std::string& w : storage) argv.push_back(&w[0]);
  return hgp::FlagParser(int(argv.size()), argv.data(), std::move(switches));
}

}  // namespace

TEST_CASE("a flag followed by another flag has no value, and says so", "[trainer][io][flags]") {
  // 47f312b took "--quiet" as the value of --kmax: "--kmax needs an integer in 1..100, got '--quiet'".
  hgp::FlagParser flags = parse({"hgp-train", "--kmax", "--quiet"}, {"quiet"});
  int32_t kmax = 5;
  bool quiet = false;
  CHECK_FALSE(flags.get_int("kmax", 1, 100, &kmax));
  CHECK(flags.error() == "--kmax needs an integer in 1..100, got none");
  CHECK(flags.get_switch("quiet", &quiet));
  CHECK(quiet);
  CHECK(kmax == 5);
  // A negative number is still a value; a string flag before another flag needs a value.
  hgp::FlagParser negative = parse({"p", "--seed", "-3", "--out", "--plot", "x.png"});
  int64_t seed = 0;
  std::string out, plot;
  CHECK(negative.get_int("seed", int64_t(-10), int64_t(10), &seed));
  CHECK(seed == -3);
  CHECK_FALSE(negative.get_string("out", &out));
  CHECK(negative.error() == "--out needs a value");
}
