// wire.hpp - LCM's wire primitives (big-endian integers and IEEE doubles, strings as
// int32 length incl. NUL + bytes + NUL) over caller memory, bounds-checked, no allocation.
// The daemon reads untrusted requests and writes replies with these instead of the
// generated encode/decode, which allocate (and decode trusts counts from the wire).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace hgpd {

inline uint64_t load_be64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}
inline uint32_t load_be32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
}
inline void store_be64(uint8_t* p, uint64_t v) {
  for (int i = 7; i >= 0; --i) { p[i] = uint8_t(v); v >>= 8; }
}
inline void store_be32(uint8_t* p, uint32_t v) {
  for (int i = 3; i >= 0; --i) { p[i] = uint8_t(v); v >>= 8; }
}
inline double load_be_double(const uint8_t* p) {
  uint64_t bits = load_be64(p);
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}
inline void store_be_double(uint8_t* p, double d) {
  uint64_t bits;
  std::memcpy(&bits, &d, 8);
  store_be64(p, bits);
}

// Reads fields in order; any read past the end sets failed() and returns zeros.
class WireReader {
 public:
  WireReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool failed() const { return failed_; }
  size_t position() const { return pos_; }
  size_t remaining() const { return failed_ ? 0 : size_ - pos_; }

  int64_t i64() { return take(8) ? int64_t(load_be64(data_ + pos_ - 8)) : 0; }
  int32_t i32() { return take(4) ? int32_t(load_be32(data_ + pos_ - 4)) : 0; }
  int16_t i16() {
    return take(2) ? int16_t((uint16_t(data_[pos_ - 2]) << 8) | data_[pos_ - 1]) : 0;
  }
  int8_t i8() { return take(1) ? int8_t(data_[pos_ - 1]) : 0; }
  double f64() { return take(8) ? load_be_double(data_ + pos_ - 8) : 0.0; }

  // A string field: *chars points into the buffer (not NUL-terminated view of *length bytes).
  // Fails unless the length is in 1..max_length+1 and the last byte is NUL.
  bool string(size_t max_length, const char** chars, size_t* length) {
    const int32_t encoded = i32();
    if (failed_ || encoded < 1 || size_t(encoded) > max_length + 1 || !take(size_t(encoded)))
      return fail();
    const uint8_t* start = data_ + pos_ - size_t(encoded);
    if (start[encoded - 1] != 0) return fail();
    *chars = reinterpret_cast<const char*>(start);
    *length = size_t(encoded) - 1;
    return true;
  }
  // Skips an array of `count` elements of `element_bytes`, returning its offset. The count
  // must already be checked against limits; this checks it against the bytes left.
  bool array(uint64_t count, size_t element_bytes, size_t* offset) {
    if (failed_ || count > (size_ - pos_) / element_bytes) return fail();
    *offset = pos_;
    pos_ += size_t(count) * element_bytes;
    return true;
  }

 private:
  bool take(size_t n) {
    if (failed_ || n > size_ - pos_) return fail();
    pos_ += n;
    return true;
  }
  bool fail() {
    failed_ = true;
    return false;
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool failed_ = false;
};

// Writes fields in order into a fixed buffer; overflow sets failed() (never writes past).
class WireWriter {
 public:
  WireWriter(uint8_t* data, size_t capacity) : data_(data), capacity_(capacity) {}
  bool failed() const { return failed_; }
  size_t size() const { return pos_; }

  void i64(int64_t v) { if (room(8)) { store_be64(data_ + pos_, uint64_t(v)); pos_ += 8; } }
  void i32(int32_t v) { if (room(4)) { store_be32(data_ + pos_, uint32_t(v)); pos_ += 4; } }
  void i16(int16_t v) {
    if (room(2)) {
      data_[pos_] = uint8_t(uint16_t(v) >> 8);
      data_[pos_ + 1] = uint8_t(v);
      pos_ += 2;
    }
  }
  void f64(double v) { if (room(8)) { store_be_double(data_ + pos_, v); pos_ += 8; } }
  void i8(int8_t v) { if (room(1)) data_[pos_++] = uint8_t(v); }
  void string(const char* chars, size_t length) {
    i32(int32_t(length + 1));
    if (room(length + 1)) {
      std::memcpy(data_ + pos_, chars, length);
      data_[pos_ + length] = 0;
      pos_ += length + 1;
    }
  }
  void string(const char* c_string) { string(c_string, std::strlen(c_string)); }

 private:
  bool room(size_t n) {
    if (failed_ || n > capacity_ - pos_) {
      failed_ = true;
      return false;
    }
    return true;
  }
  uint8_t* data_;
  size_t capacity_;
  size_t pos_ = 0;
  bool failed_ = false;
};

// Bytes of an LCM string field holding `length` characters.
constexpr size_t wire_string_bytes(size_t length) { return 4 + length + 1; }

}  // namespace hgpd
