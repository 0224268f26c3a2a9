#include "ocu/model/session_file.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include "shared/protocol/datagram.h"
#include "shared/protocol/wire.h"

namespace kestrel::ocu::model {
namespace {

// Size field and receive time before the payload, CRC after it.
constexpr size_t kRecordPrefixBytes = 4 + 8;
constexpr size_t kRecordOverheadBytes = kRecordPrefixBytes + 4;
// Magic, format version, protocol version, wall time, and the address string's byte count.
constexpr size_t kHeaderFixedBytes = sizeof(kSessionMagic) + 2 + 1 + 8 + 2;

// CRC-32 (IEEE 802.3, reflected, as zlib's): catches corrupt bytes that would still decode.
uint32_t Crc32(const uint8_t* data, size_t size, uint32_t crc = 0) {
  static const std::array<uint32_t, 256> kTable = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = kTable[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

uint32_t LoadU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

uint64_t LoadU64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::string At(size_t index, uint64_t offset) {
  return "record " + std::to_string(index) + " at offset " + std::to_string(offset) + ": ";
}

}  // namespace

SessionWriter::~SessionWriter() { Close(); }

bool SessionWriter::Open(const std::string& path, const SessionHeader& header) {
  Close();
  path_ = path;
  error_.clear();
  buffer_.clear();
  bytes_ = 0;
  records_ = 0;
  last_time_ = last_flush_ = Duration{0};
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) return Fail(std::strerror(errno));
  // Unbuffered: this class buffers, so a write error shows at the flush that caused it.
  std::setvbuf(file_, nullptr, _IONBF, 0);

  protocol::ByteWriter w(&buffer_);
  w.PutBytes(reinterpret_cast<const uint8_t*>(kSessionMagic), sizeof(kSessionMagic));
  w(kSessionFormatVersion);
  w(protocol::kProtocolVersion);
  w(header.start_wall_time_us);
  w(header.agent_address);
  w(Crc32(buffer_.data(), buffer_.size()));
  bytes_ = buffer_.size();
  return Flush();
}

bool SessionWriter::Append(Duration time, const protocol::Message& message) {
  if (!file_) return false;
  time = std::max(time, last_time_);
  last_time_ = time;
  const size_t start = buffer_.size();
  protocol::ByteWriter w(&buffer_);
  w(uint32_t{0});  // the payload's size, set once encoded
  w(static_cast<uint64_t>(time.count()));
  protocol::EncodeMessage(message, &buffer_);
  const uint32_t payload_bytes = static_cast<uint32_t>(buffer_.size() - start - kRecordPrefixBytes);
  std::memcpy(buffer_.data() + start, &payload_bytes, sizeof payload_bytes);
  w(Crc32(buffer_.data() + start, buffer_.size() - start));
  bytes_ += buffer_.size() - start;
  ++records_;
  if (buffer_.size() >= kMaxBufferedBytes) return Flush();
  return FlushIfDue(time);
}

bool SessionWriter::FlushIfDue(Duration time) {
  if (!file_) return false;
  if (time - last_flush_ < Seconds(kFlushPeriodS)) return true;
  last_flush_ = time;
  return Flush();
}

bool SessionWriter::Flush() {
  if (!file_) return false;
  if (buffer_.empty()) return true;
  errno = 0;
  const size_t written = std::fwrite(buffer_.data(), 1, buffer_.size(), file_);
  if (written != buffer_.size()) return Fail(errno ? std::strerror(errno) : "short write");
  buffer_.clear();
  return true;
}

bool SessionWriter::Close() {
  if (!file_) return error_.empty();
  const bool flushed = Flush();
  if (!file_) return false;  // Flush failed and closed it
  const int closed = std::fclose(file_);
  file_ = nullptr;
  if (closed != 0 && flushed) {
    error_ = "closing " + path_ + ": " + std::strerror(errno);
    return false;
  }
  return flushed;
}

bool SessionWriter::Fail(const std::string& what) {
  error_ = "writing " + path_ + ": " + what;
  if (file_) std::fclose(file_);
  file_ = nullptr;
  buffer_.clear();
  return false;
}

SessionReader::~SessionReader() {
  if (file_) std::fclose(file_);
}

bool SessionReader::ReadAt(uint64_t offset, uint8_t* out, size_t size) {
  if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) return false;
  return std::fread(out, 1, size, file_) == size;
}

bool SessionReader::Open(const std::string& path) {
  if (file_) std::fclose(file_);
  header_ = SessionHeader();
  records_.clear();
  problem_.clear();
  problem_offset_.reset();
  error_.clear();
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) {
    error_ = path + ": " + std::strerror(errno);
    return false;
  }
  fseeko(file_, 0, SEEK_END);
  const uint64_t file_bytes = static_cast<uint64_t>(ftello(file_));

  std::vector<uint8_t> head(kHeaderFixedBytes);
  if (file_bytes < head.size() || !ReadAt(0, head.data(), head.size()) ||
      std::memcmp(head.data(), kSessionMagic, sizeof(kSessionMagic)) != 0) {
    error_ = path + ": not a Kestrel session file";
    return false;
  }
  uint16_t format = 0;
  std::memcpy(&format, head.data() + 8, sizeof format);
  if (format != kSessionFormatVersion) {
    error_ = path + ": session format " + std::to_string(format) + ", this build reads " +
             std::to_string(kSessionFormatVersion);
    return false;
  }
  uint16_t address_bytes = 0;
  std::memcpy(&address_bytes, head.data() + kHeaderFixedBytes - 2, sizeof address_bytes);
  const size_t header_bytes = kHeaderFixedBytes + address_bytes + 4;
  head.resize(header_bytes);
  if (file_bytes < header_bytes ||
      !ReadAt(kHeaderFixedBytes, head.data() + kHeaderFixedBytes, address_bytes + 4)) {
    error_ = path + ": header cut short";
    return false;
  }
  if (Crc32(head.data(), header_bytes - 4) != LoadU32(head.data() + header_bytes - 4)) {
    error_ = path + ": header corrupt (CRC mismatch)";
    return false;
  }
  header_.protocol_version = head[10];
  header_.start_wall_time_us = LoadU64(head.data() + 11);
  header_.agent_address.assign(reinterpret_cast<const char*>(head.data()) + kHeaderFixedBytes,
                               address_bytes);
  if (header_.protocol_version != protocol::kProtocolVersion) {
    error_ = path + ": recorded with protocol version " + std::to_string(header_.protocol_version) +
             ", this build speaks " + std::to_string(protocol::kProtocolVersion);
    return false;
  }
  Index(header_bytes, file_bytes);
  return true;
}

void SessionReader::Index(uint64_t offset, uint64_t file_bytes) {
  auto stop = [this](uint64_t at, std::string why) {
    problem_ = At(records_.size(), at) + why;
    problem_offset_ = at;
  };
  std::vector<uint8_t> record;
  while (offset < file_bytes) {
    const uint64_t left = file_bytes - offset;
    if (left < kRecordOverheadBytes) {
      return stop(offset, "truncated (" + std::to_string(left) +
                              " bytes, a record needs at least " +
                              std::to_string(kRecordOverheadBytes + 2) + ")");
    }
    record.resize(kRecordPrefixBytes);
    if (!ReadAt(offset, record.data(), record.size())) return stop(offset, "read error");
    const uint32_t payload_bytes = LoadU32(record.data());
    if (payload_bytes < protocol::kMinPayloadBytes || payload_bytes > kMaxSessionRecordBytes)
      return stop(offset, "corrupt (payload size " + std::to_string(payload_bytes) + ")");
    const uint64_t record_bytes = kRecordOverheadBytes + uint64_t{payload_bytes};
    if (record_bytes > left) {
      return stop(offset, "truncated (needs " + std::to_string(record_bytes) + " bytes, " +
                              std::to_string(left) + " left)");
    }
    record.resize(record_bytes);
    if (!ReadAt(offset + kRecordPrefixBytes, record.data() + kRecordPrefixBytes,
                record_bytes - kRecordPrefixBytes))
      return stop(offset, "read error");
    if (Crc32(record.data(), record_bytes - 4) != LoadU32(record.data() + record_bytes - 4))
      return stop(offset, "corrupt (CRC mismatch)");
    const Duration time{static_cast<int64_t>(LoadU64(record.data() + 4))};
    if (time.count() < 0 || (!records_.empty() && time < records_.back().time))
      return stop(offset, "corrupt (time goes backwards)");
    protocol::DecodeResult decoded =
        protocol::DecodeMessage(record.data() + kRecordPrefixBytes, payload_bytes);
    if (decoded.error != protocol::DecodeError::kNone) {
      return stop(offset, decoded.unknown_id ? "unknown message id"
                                             : std::string("corrupt message (") +
                                                   protocol::ToString(decoded.error) + ")");
    }
    SessionRecordInfo info;
    info.offset = offset;
    info.payload_bytes = payload_bytes;
    info.time = time;
    info.id = protocol::InfoOf(decoded.message).id;
    if (const auto* frame = std::get_if<protocol::VideoFrame>(&decoded.message))
      info.video_mode = frame->mode;
    records_.push_back(info);
    offset += record_bytes;
  }
}

std::optional<protocol::Message> SessionReader::Read(size_t i) {
  if (!file_ || i >= records_.size()) {
    error_ = "no record " + std::to_string(i);
    return std::nullopt;
  }
  const SessionRecordInfo& info = records_[i];
  payload_.resize(info.payload_bytes);
  if (!ReadAt(info.offset + kRecordPrefixBytes, payload_.data(), payload_.size())) {
    error_ = At(i, info.offset) + "cannot be read again";
    return std::nullopt;
  }
  protocol::DecodeResult decoded = protocol::DecodeMessage(payload_.data(), payload_.size());
  if (decoded.error != protocol::DecodeError::kNone) {
    error_ = At(i, info.offset) + "changed since it was indexed";
    return std::nullopt;
  }
  return std::move(decoded.message);
}

size_t SessionReader::FirstAfter(Duration time) const {
  const auto it =
      std::upper_bound(records_.begin(), records_.end(), time,
                       [](Duration t, const SessionRecordInfo& r) { return t < r.time; });
  return static_cast<size_t>(it - records_.begin());
}

}  // namespace kestrel::ocu::model
