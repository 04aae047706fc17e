// temp_dir.hpp - a fresh directory under TMPDIR (or /tmp) for one test, removed with
// everything in it when the test ends; `path` is empty if it could not be made.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <unistd.h>

namespace hgp_test {

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& prefix = "hgp_test") {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/" + prefix + "_XXXXXX";
    if (mkdtemp(&pattern[0])) path = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    if (!path.empty()) std::filesystem::remove_all(path, ignored);
  }
  std::filesystem::path operator/(const std::string& name) const { return std::filesystem::path(path) / name; }
  const std::string& string() const { return path; }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace hgp_test
