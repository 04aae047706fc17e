// temp_dir.hpp - a fresh directory under TMPDIR (or /tmp) for one test, removed with
// everything in it when the test ends. If it cannot be made the constructor throws, which
// fails the test: a path under an empty directory name would be one under /.
#pragma once

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <unistd.h>

namespace hgp_test {

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& prefix = "hgp_test") {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/" + prefix + "_XXXXXX";
    if (!mkdtemp(&pattern[0]))
      throw std::runtime_error("cannot make a temporary directory " + pattern + ": " + std::strerror(errno));
    path = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
  std::filesystem::path operator/(const std::string& name) const { return std::filesystem::path(path) / name; }
  const std::string& string() const { return path; }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace hgp_test
