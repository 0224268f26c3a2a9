#include "shared/protocol/wire.h"

#include <algorithm>

namespace kestrel::protocol {

const char* ToString(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: return "ok";
    case DecodeError::kTruncated: return "truncated";
    case DecodeError::kBadLength: return "bad length";
    case DecodeError::kBadValue: return "bad value";
  }
  return "unknown";
}

void ByteWriter::operator()(const std::string& s) {
  const size_t n = std::min<size_t>(s.size(), 0xFFFF);
  PutScalar(static_cast<uint16_t>(n));
  PutBytes(reinterpret_cast<const uint8_t*>(s.data()), n);
}

void ByteReader::operator()(std::string& s) {
  uint16_t n = 0;
  GetScalar(n);
  if (!ok()) return;
  if (n > remaining()) return Fail(DecodeError::kBadLength);
  s.assign(reinterpret_cast<const char*>(data_ + pos_), n);
  pos_ += n;
}

void ByteReader::GetBytes(uint8_t* out, size_t size) {
  if (!ok()) return;
  if (size > remaining()) return Fail(DecodeError::kTruncated);
  std::memcpy(out, data_ + pos_, size);
  pos_ += size;
}

}  // namespace kestrel::protocol
