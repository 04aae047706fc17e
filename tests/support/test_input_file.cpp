// The one input-file path (support/input_file.hpp): a FIFO or device is refused at
// once, never read or waited on, and the size is capped before anything is read (issue 16,
// item 3).
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "input_file.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;

TEST_CASE("an input file is read whole when regular and within its cap", "[lib][support]") {
  const hgp_test::TempDir scratch("hgp_test_input_file");
  const fs::path dir = scratch.path;
  std::ofstream(dir / "a") << "hello";
  std::string text, error;
  REQUIRE(hgp::read_input_file((dir / "a").string(), 5, &text, &error));
  CHECK(text == "hello");
  CHECK_FALSE(hgp::read_input_file((dir / "a").string(), 4, &text, &error));
  CHECK_THAT(error, Catch::Contains("5 bytes, more than the 4"));
  CHECK_FALSE(hgp::read_input_file((dir / "missing").string(), 5, &text, &error));
  CHECK_THAT(error, Catch::Contains("missing: cannot open for reading"));
}

TEST_CASE("a FIFO, a device or a directory is refused without blocking or reading", "[lib][support]") {
  const hgp_test::TempDir scratch("hgp_test_input_file");
  const fs::path dir = scratch.path;
  const fs::path fifo = dir / "fifo";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  std::string text, error;
  // No writer ever opens the FIFO: a blocking open() would hang this test.
  CHECK_FALSE(hgp::read_input_file(fifo.string(), 1 << 20, &text, &error));
  CHECK_THAT(error, Catch::Contains("is a FIFO, not a regular file"));
  CHECK_FALSE(hgp::read_input_file("/dev/zero", uint64_t(1) << 40, &text, &error));
  CHECK_THAT(error, Catch::Contains("/dev/zero: is a character device"));
  CHECK(text.empty());
  CHECK_FALSE(hgp::read_input_file(dir.string(), 1 << 20, &text, &error));
  CHECK_THAT(error, Catch::Contains("is a directory"));
}
