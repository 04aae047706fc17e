#include "data_files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <climits>

#ifndef HGP_SOURCE_DIR
#error "HGP_SOURCE_DIR must name the source tree (set by support/CMakeLists.txt)"
#endif

namespace hgp {
namespace {

bool is_file(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// PREFIX/bin/program -> PREFIX/share/hgp/
std::string installed_data_dir() {
  char exe[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n <= 0) return "";
  std::string dir(exe, size_t(n));
  for (int up = 0; up < 2; ++up) {
    const size_t slash = dir.rfind('/');
    if (slash == std::string::npos) return "";
    dir.resize(slash);
  }
  return dir + "/share/hgp/";
}

}  // namespace

std::string data_file(const std::string& relative) {
  const std::string installed = installed_data_dir() + relative;
  if (is_file(installed)) return installed;
  const std::string in_source = relative.rfind("models/", 0) == 0 ? "sim/" + relative : relative;
  return std::string(HGP_SOURCE_DIR) + "/" + in_source;
}

}  // namespace hgp
