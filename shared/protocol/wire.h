#pragma once
// Little-endian, bounds-checked encoding of message fields. Every message struct lists its fields
// once (a static Fields(self, f) template) and the same list drives encoding and decoding.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace kestrel::protocol {

// Why a decode failed; the reader stops at the first error and the message is discarded whole.
enum class DecodeError : uint8_t {
  kNone = 0,
  kTruncated,     // a field runs past the end of the payload
  kBadLength,     // a length field or the payload size disagrees with the data
  kBadValue,      // an enum or flag outside its allowed values
};

const char* ToString(DecodeError e);

// Counts the fewest bytes a value of a message struct can encode to (empty strings and vectors),
// so that a decoder can refuse an element count that cannot fit in what is left.
struct MinEncodedSize {
  size_t bytes = 0;
  template <class T>
  std::enable_if_t<std::is_arithmetic_v<T> || std::is_enum_v<T>> operator()(const T&) {
    bytes += sizeof(T);
  }
  void operator()(const std::string&) { bytes += 2; }
  template <class T>
  void operator()(const std::vector<T>&) {
    bytes += 4;
  }
  template <class T, size_t N>
  void operator()(const T (&a)[N]) {
    for (const T& e : a) (*this)(e);
  }
};

// Appends little-endian fields to a byte vector.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<uint8_t>* out) : out_(out) {}

  template <class T>
  std::enable_if_t<std::is_arithmetic_v<T>> operator()(const T& v) {
    PutScalar(v);
  }
  template <class T>
  std::enable_if_t<std::is_enum_v<T>> operator()(const T& v) {
    PutScalar(static_cast<std::underlying_type_t<T>>(v));
  }
  // Strings carry a u16 byte count: at most 65535 bytes (longer strings are cut at encode time).
  void operator()(const std::string& s);
  // Vectors carry a u32 element count.
  template <class T>
  void operator()(const std::vector<T>& v) {
    PutScalar(static_cast<uint32_t>(v.size()));
    if constexpr (std::is_arithmetic_v<T>) {
      for (const T& e : v) PutScalar(e);
    } else {
      for (const T& e : v) T::Fields(e, *this);
    }
  }
  template <class T, size_t N>
  void operator()(const T (&a)[N]) {
    for (const T& e : a) (*this)(e);
  }

  // Appends raw bytes without a length prefix.
  void PutBytes(const uint8_t* data, size_t size) { out_->insert(out_->end(), data, data + size); }

 private:
  template <class T>
  void PutScalar(T v) {
    static_assert(std::is_arithmetic_v<T>);
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // the supported targets (x86-64, ARM) are little-endian
    out_->insert(out_->end(), b, b + sizeof(T));
  }
  std::vector<uint8_t>* out_;
};

// Reads little-endian fields from a byte span; never reads past its end and never trusts a length.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  template <class T>
  std::enable_if_t<std::is_arithmetic_v<T>> operator()(T& v) {
    GetScalar(v);
  }
  template <class T>
  std::enable_if_t<std::is_enum_v<T>> operator()(T& v) {
    std::underlying_type_t<T> raw{};
    GetScalar(raw);
    v = static_cast<T>(raw);
    if (ok() && !IsValid(v)) Fail(DecodeError::kBadValue);  // IsValid found by ADL
  }
  void operator()(std::string& s);
  template <class T>
  void operator()(std::vector<T>& v) {
    uint32_t count = 0;
    GetScalar(count);
    if (!ok()) return;
    // A count of elements that cannot fit in what is left is a lie: refuse it before allocating.
    if (count > remaining() / MinElementBytes<T>()) return Fail(DecodeError::kBadLength);
    v.assign(count, T{});
    for (T& e : v) {
      if constexpr (std::is_arithmetic_v<T>) {
        GetScalar(e);
      } else {
        T::Fields(e, *this);
      }
      if (!ok()) return;
    }
  }
  template <class T, size_t N>
  void operator()(T (&a)[N]) {
    for (T& e : a) (*this)(e);
  }

  // Copies `size` raw bytes into out.
  void GetBytes(uint8_t* out, size_t size);

  bool ok() const { return error_ == DecodeError::kNone; }
  DecodeError error() const { return error_; }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }
  const uint8_t* cursor() const { return data_ + pos_; }
  // Marks the read as failed; later reads do nothing.
  void Fail(DecodeError e) {
    if (ok()) error_ = e;
  }

 private:
  template <class T>
  static size_t MinElementBytes() {
    if constexpr (std::is_arithmetic_v<T>) {
      return sizeof(T);
    } else {
      static const size_t kBytes = [] {
        MinEncodedSize size;
        const T empty{};
        T::Fields(empty, size);
        return size.bytes > 0 ? size.bytes : size_t{1};
      }();
      return kBytes;
    }
  }
  template <class T>
  void GetScalar(T& v) {
    if (!ok()) return;
    if (remaining() < sizeof(T)) return Fail(DecodeError::kTruncated);
    std::memcpy(&v, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  DecodeError error_ = DecodeError::kNone;
};

}  // namespace kestrel::protocol
