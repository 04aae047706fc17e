#include "input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hgp {

const char* file_kind(unsigned mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool InputFile::open(const std::string& path, uint64_t max_bytes, std::string* error) {
  path_ = path;
  // O_NONBLOCK: opening a FIFO without a writer returns at once instead of waiting for one.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) {
    *error = path + ": cannot open for reading: " + std::strerror(errno);
    return false;
  }
  struct stat st;
  if (fstat(fd_, &st) != 0) {
    *error = path + ": cannot stat: " + std::strerror(errno);
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    *error = path + ": is " + file_kind(st.st_mode) + ", not a regular file";
    return false;
  }
  size_ = uint64_t(st.st_size);
  if (size_ > max_bytes) {
    *error = path + ": " + std::to_string(size_) + " bytes, more than the " +
             std::to_string(max_bytes) + " this input may have";
    return false;
  }
  return true;
}

bool InputFile::read(void* buffer, size_t bytes, std::string* error) {
  auto* out = static_cast<char*>(buffer);
  while (bytes > 0) {
    const ssize_t n = ::read(fd_, out, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *error = path_ + ": read error: " + std::strerror(errno);
      return false;
    }
    if (n == 0) {
      *error = path_ + ": ended early (the file shrank while being read)";
      return false;
    }
    out += n;
    bytes -= size_t(n);
  }
  return true;
}

bool InputFile::at_end(std::string* error) {
  char extra;
  ssize_t n;
  do n = ::read(fd_, &extra, 1);
  while (n < 0 && errno == EINTR);
  if (n == 0) return true;
  *error = n < 0 ? path_ + ": read error: " + std::strerror(errno)
                 : path_ + ": grew while being read";
  return false;
}

bool read_input_file(const std::string& path, uint64_t max_bytes, std::string* contents,
                     std::string* error) {
  InputFile file;
  if (!file.open(path, max_bytes, error)) return false;
  contents->assign(size_t(file.size()), '\0');
  return file.read(&(*contents)[0], contents->size(), error) && file.at_end(error);
}

}  // namespace hgp
