// input_file.hpp - the one way hgp programs open a file they read: without blocking (a FIFO
// or a device at the path must not hang the caller), only when it is a regular file (checked
// with fstat on the opened descriptor, so a swap after the check cannot slip past it), and
// with its size capped before anything is read or allocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hgp {

class InputFile {
 public:
  InputFile() = default;
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  // Opens `path` for reading. False with a one-line *error naming the path when it cannot be
  // opened, is not a regular file, or holds more than max_bytes.
  bool open(const std::string& path, uint64_t max_bytes, std::string* error);
  // The size fstat gave at open (bytes).
  uint64_t size() const { return size_; }
  // Reads exactly `bytes` more bytes into `buffer`; false with *error on a read error or
  // an early end (the file shrank while being read).
  bool read(void* buffer, size_t bytes, std::string* error);
  // True when the file has no bytes past what was read (it did not grow while being read).
  bool at_end(std::string* error);

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
  std::string path_;
};

// The whole file at `path` (regular, at most max_bytes) into *contents.
bool read_input_file(const std::string& path, uint64_t max_bytes, std::string* contents,
                     std::string* error);

// What a file of this st_mode is, for messages: "a directory", "a FIFO", ...
const char* file_kind(unsigned mode);

}  // namespace hgp
