// hgp-train inspect (offline_trainer/src/model_inspect.cpp): what a model file says is printed
// safely, and only regular files are read.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdio>
#include <string>

#include "hgp/hgp.h"
#include "model_spec.hpp"
#include "model_inspect.hpp"
#include "synthetic_model.hpp"

TEST_CASE("inspect escapes a model name with terminal escape sequences", "[trainer][inspect]") {
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 2, sizes.n_u = 1, sizes.n_modes = 2, sizes.n_transitions = 1, sizes.n_inducing = 4, sizes.n_sv = 8;
  hgp::ModelSpec spec = hgp_test::synthetic_model(sizes, 2);
  spec.name = "\x1b]0;owned\x07\x1b[2Jname";
  spec.state_names = {"p\x1b[31m", "v"};
  const std::string path = "/tmp/hgp_test_inspect_" + std::to_string(getpid()) + ".hgp";
  std::string error, text;
  REQUIRE(hgp::save_model(spec, path, &error));
  REQUIRE(hgp::inspect_model_file(path, &text, &error));
  std::remove(path.c_str());
  CHECK_THAT(text, Catch::Contains("\\x1b]0;owned\\x07\\x1b[2Jname") && Catch::Contains("p\\x1b[31m,v"));
  CHECK(text.find('\x1b') == std::string::npos);
  CHECK(text.find('\x07') == std::string::npos);
}

TEST_CASE("inspect refuses a device instead of reading it", "[trainer][inspect]") {
  // 47f312b read /dev/zero until std::bad_alloc.
  std::string error, text;
  CHECK_FALSE(hgp::inspect_model_file("/dev/zero", &text, &error));
  CHECK_THAT(error, Catch::Contains("/dev/zero: is a character device"));
}
