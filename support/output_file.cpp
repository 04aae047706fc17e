#include "output_file.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include "input_file.hpp"

namespace hgp {
namespace {

std::string directory_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string name_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// 12 characters from the kernel's random pool (a counter and the pid if it fails).
std::string random_tag() {
  static const char kAlphabet[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  static unsigned counter = 0;
  unsigned char bytes[12];
  if (getrandom(bytes, sizeof(bytes), GRND_NONBLOCK) != ssize_t(sizeof(bytes))) {
    const uint64_t fallback = (uint64_t(getpid()) << 32) ^ uint64_t(++counter) * 0x9e3779b97f4a7c15ull;
    for (size_t i = 0; i < sizeof(bytes); ++i) bytes[i] = (unsigned char)(fallback >> (5 * i));
  }
  std::string tag;
  for (unsigned char b : bytes) tag += kAlphabet[b % (sizeof(kAlphabet) - 1)];
  return tag;
}

}  // namespace

bool check_output_path(const std::string& path, std::string* error) {
  if (path.empty() || path.back() == '/') {
    *error = "'" + path + "' is not a file name to write";
    return false;
  }
  struct stat st;
  if (lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return true;
    *error = path + ": cannot check the output path: " + std::strerror(errno);
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    *error = path + ": is " + std::string(file_kind(st.st_mode)) +
             "; refusing to replace it (an output path must be absent or a regular file)";
    return false;
  }
  return true;
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
  temporary_.clear();
}

bool OutputFile::open(const std::string& path, std::string* error) {
  discard();
  if (!check_output_path(path, error)) return false;
  path_ = path;
  for (int attempt = 0; attempt < 16; ++attempt) {
    const std::string candidate = directory_of(path) + "/.tmp-" + random_tag() + "-" + name_of(path);
    fd_ = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ >= 0) {
      temporary_ = candidate;
      return true;
    }
    if (errno != EEXIST) {
      *error = path + ": cannot open for writing (a temporary file in " + directory_of(path) +
               "): " + std::strerror(errno);
      return false;
    }
  }
  *error = path + ": cannot open for writing (a temporary file in " + directory_of(path) +
           "): every name tried exists";
  return false;
}

bool OutputFile::write(const void* data, size_t bytes, std::string* error) {
  if (fd_ < 0) {
    *error = path_ + ": not open for writing";
    return false;
  }
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(fd_, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *error = path_ + ": write failed: " + std::strerror(errno);
      discard();
      return false;
    }
    p += n;
    bytes -= size_t(n);
  }
  return true;
}

bool OutputFile::commit(std::string* error) {
  if (fd_ < 0) {
    *error = path_ + ": not open for writing";
    return false;
  }
  const bool synced = ::fsync(fd_) == 0;
  const bool closed = ::close(fd_) == 0;
  fd_ = -1;
  if (!synced || !closed) {
    *error = path_ + ": write failed: " + std::strerror(errno);
    discard();
    return false;
  }
  // Checked again: the path may have become a device or a link while the file was written.
  if (!check_output_path(path_, error)) {
    discard();
    return false;
  }
  if (::rename(temporary_.c_str(), path_.c_str()) != 0) {
    *error = path_ + ": cannot rename the temporary into place: " + std::strerror(errno);
    discard();
    return false;
  }
  temporary_.clear();
  const int dir = ::open(directory_of(path_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);  // so the rename itself survives a crash
    ::close(dir);
  }
  return true;
}

bool write_output_file(const std::string& path, const void* data, size_t bytes,
                       std::string* error) {
  OutputFile file;
  return file.open(path, error) && file.write(data, bytes, error) && file.commit(error);
}

}  // namespace hgp
