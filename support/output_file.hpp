// output_file.hpp - the one way hgp programs write a file. The path must be absent or a
// regular file (a device, FIFO, directory or symbolic link there is refused, never replaced);
// the bytes go to a uniquely named temporary in the same directory, created with
// O_CREAT | O_EXCL | O_NOFOLLOW (a planted file or link cannot be written through), which is
// fsync'd and renamed over the path, and the directory fsync'd. A reader of the path (hgpd's
// SIGHUP reload) sees the old file or the whole new one; on any failure the old file is
// untouched and the temporary removed.
#pragma once

#include <cstddef>
#include <string>

namespace hgp {

// False with a one-line *error when `path` exists and is not a regular file. Programs call
// it before long work, so a bad --out is refused at once; OutputFile checks again.
bool check_output_path(const std::string& path, std::string* error);

class OutputFile {
 public:
  OutputFile() = default;
  ~OutputFile();  // removes the temporary unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Checks `path` and creates the temporary next to it.
  bool open(const std::string& path, std::string* error);
  bool write(const void* data, size_t bytes, std::string* error);
  bool write(const std::string& text, std::string* error) {
    return write(text.data(), text.size(), error);
  }
  // The temporary, for a helper program that writes the file itself (a plot script). It
  // ends with the path's own name, so a tool that picks the format by extension still can.
  const std::string& temporary_path() const { return temporary_; }
  // fsync, rename over the path (checked once more), fsync the directory.
  bool commit(std::string* error);

 private:
  void discard();
  int fd_ = -1;
  std::string path_, temporary_;
};

// Writes `contents` to `path` through an OutputFile.
bool write_output_file(const std::string& path, const void* data, size_t bytes,
                       std::string* error);
inline bool write_output_file(const std::string& path, const std::string& contents,
                              std::string* error) {
  return write_output_file(path, contents.data(), contents.size(), error);
}

}  // namespace hgp
