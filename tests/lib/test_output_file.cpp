// The one output-file path (support/output_file.hpp): what is at the path is replaced
// only when it is a regular file, the temporary cannot be planted, and a failure leaves the
// old file and no temporary behind (issue 16, items 1 and 2).
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include "model_spec.hpp"
#include "output_file.hpp"
#include "synthetic_model.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
  return names;
}

}  // namespace

TEST_CASE("an output file replaces a regular file and leaves no temporary", "[lib][support]") {
  const hgp_test::TempDir scratch("hgp_test_output_file");
  const fs::path dir = scratch.path;
  const std::string path = (dir / "out.txt").string();
  std::string error;
  REQUIRE(hgp::write_output_file(path, "first", &error));
  REQUIRE(hgp::write_output_file(path, "second", &error));
  CHECK(contents(path) == "second");
  CHECK(names_in(dir) == std::set<std::string>{"out.txt"});
}

TEST_CASE("an output path that is a FIFO, a directory, a symlink or a device is refused, not replaced",
          "[lib][support]") {
  const hgp_test::TempDir scratch("hgp_test_output_file");
  const fs::path dir = scratch.path;
  const fs::path fifo = dir / "fifo", subdir = dir / "subdir", link = dir / "link", target = dir / "target";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  fs::create_directory(subdir);
  std::ofstream(target) << "target";
  fs::create_symlink(target, link);
  std::vector<std::pair<fs::path, const char*>> cases = {
      {fifo, "is a FIFO"}, {subdir, "is a directory"}, {link, "is a symbolic link"}};
  // The issue's `mknod x c 1 3` (/dev/null's numbers), where the test may make device nodes.
  const fs::path device = dir / "device";
  if (mknod(device.c_str(), S_IFCHR | 0600, makedev(1, 3)) == 0) cases.push_back({device, "is a character device"});
  else WARN("mknod not permitted here: the device case is not run");
  for (const auto& [path, kind] : cases) {
    INFO(path);
    std::string error;
    CHECK_FALSE(hgp::check_output_path(path.string(), &error));
    CHECK_FALSE(hgp::write_output_file(path.string(), "data", &error));
    CHECK_THAT(error, Catch::Contains(kind) && Catch::Contains("refusing to replace it"));
    struct stat st;
    REQUIRE(lstat(path.c_str(), &st) == 0);
    CHECK_FALSE(S_ISREG(st.st_mode));  // still what it was
  }
  CHECK(contents(target) == "target");
  std::set<std::string> expected = {"fifo", "subdir", "link", "target"};
  if (fs::exists(fs::symlink_status(device))) expected.insert("device");
  CHECK(names_in(dir) == expected);  // no temporary left
}

TEST_CASE("save_model writes through a planted M.tmp symlink no more", "[lib][support][format]") {
  // 47f312b wrote M.tmp with fopen (following a symlink there) and renamed the link over M.
  const hgp_test::TempDir scratch("hgp_test_output_file");
  const fs::path dir = scratch.path;
  const fs::path model = dir / "M", planted = dir / "M.tmp", victim = dir / "victim";
  std::ofstream(victim) << "precious";
  fs::create_symlink(victim, planted);
  hgp_test::SyntheticSizes sizes;
  sizes.n_x = 2, sizes.n_u = 1, sizes.n_modes = 2, sizes.n_transitions = 1, sizes.n_inducing = 4, sizes.n_sv = 8;
  std::string error;
  REQUIRE(hgp::save_model(hgp_test::synthetic_model(sizes, 3), model.string(), &error));
  CHECK(contents(victim) == "precious");
  CHECK(fs::is_symlink(planted));
  CHECK(fs::is_regular_file(fs::symlink_status(model)));
  CHECK(names_in(dir) == std::set<std::string>{"M", "M.tmp", "victim"});
}

TEST_CASE("an output file abandoned or failing at commit leaves the old file and no temporary",
          "[lib][support]") {
  const hgp_test::TempDir scratch("hgp_test_output_file");
  const fs::path dir = scratch.path;
  const std::string path = (dir / "out").string();
  std::string error;
  REQUIRE(hgp::write_output_file(path, "old", &error));
  {
    hgp::OutputFile file;
    REQUIRE(file.open(path, &error));
    REQUIRE(file.write("new but never committed", &error));
    CHECK(fs::exists(file.temporary_path()));
    CHECK(file.temporary_path().find("out") != std::string::npos);  // keeps the name's extension
  }
  CHECK(contents(path) == "old");
  CHECK(names_in(dir) == std::set<std::string>{"out"});
  // The path becomes a FIFO while the file is written: the commit refuses to replace it.
  hgp::OutputFile file;
  REQUIRE(file.open(path, &error));
  REQUIRE(file.write("new", &error));
  fs::remove(path);
  REQUIRE(mkfifo(path.c_str(), 0600) == 0);
  CHECK_FALSE(file.commit(&error));
  CHECK_THAT(error, Catch::Contains("is a FIFO"));
  CHECK(names_in(dir) == std::set<std::string>{"out"});
  // A directory that does not exist: one line naming the path.
  CHECK_FALSE(hgp::write_output_file((dir / "missing" / "out").string(), "x", &error));
  CHECK_THAT(error, Catch::Contains("missing/out: cannot open for writing"));
}
