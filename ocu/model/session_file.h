#pragma once
// A recorded session: every message an OCU received from its agent, with its receive time, in the
// link protocol's own message encoding (catalog.h EncodeMessage/DecodeMessage). Qt-free.
//
// Layout, little-endian:
//   header   "KSESSION" (8 bytes), format version u16, protocol version u8, start wall time u64
//            (microseconds since the Unix epoch, UTC), agent address [u16 byte count][bytes],
//            CRC-32 u32 of the header's bytes before it
//   records  payload bytes u32, receive time u64 (nanoseconds since the start, never decreasing),
//            payload ([u16 message id][fields], exactly as on the link), CRC-32 u32 of the size,
//            time and payload
// A reader never trusts a size: a record that runs past the end is a cut tail, one whose CRC or
// decode fails is corrupt; both end the index there and keep every record before.

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/catalog.h"
#include "shared/time/time.h"

namespace kestrel::ocu::model {

inline constexpr char kSessionMagic[8] = {'K', 'S', 'E', 'S', 'S', 'I', 'O', 'N'};
inline constexpr uint16_t kSessionFormatVersion = 1;
// Bounds a record's payload: a protocol object is at most 16 MiB (fragmenter.h).
inline constexpr uint32_t kMaxSessionRecordBytes = 16u << 20;

struct SessionHeader {
  uint8_t protocol_version = 0;     // of the messages' encoding; the writer sets the current one
  uint64_t start_wall_time_us = 0;  // when recording started, since the Unix epoch (UTC)
  std::string agent_address;        // "a.b.c.d:port" the OCU was connected to
};

// Appends records to a new session file, flushing them to the file at least once per flush
// period of record time, so a crash of the OCU loses at most that much.
class SessionWriter {
 public:
  static constexpr double kFlushPeriodS = 1.0;
  static constexpr size_t kMaxBufferedBytes = 1 << 20;

  SessionWriter() = default;
  ~SessionWriter();
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // Creates path (replacing any file there) and writes the header with the current protocol
  // version; returns false with error() set when the file cannot be created or written.
  bool Open(const std::string& path, const SessionHeader& header);
  // Buffers one record received at time since the start (an earlier time than the last record's
  // is written as the last's) and flushes when due; returns false with error() on a write error.
  bool Append(Duration time, const protocol::Message& message);
  // Flushes when the last flush is a flush period older than time; false on a write error.
  bool FlushIfDue(Duration time);
  // Writes every buffered record to the file; false with error() set when that failed.
  bool Flush();
  // Flushes and closes; false when the last bytes could not be written.
  bool Close();

  bool is_open() const { return file_ != nullptr; }
  const std::string& error() const { return error_; }
  // Bytes of the file, counting those still buffered.
  uint64_t bytes() const { return bytes_; }
  uint64_t records() const { return records_; }

 private:
  bool Fail(const std::string& what);

  std::FILE* file_ = nullptr;
  std::string path_;
  std::string error_;
  std::vector<uint8_t> buffer_;
  uint64_t bytes_ = 0;
  uint64_t records_ = 0;
  Duration last_time_{0};
  Duration last_flush_{0};
};

// Where one record is and what it holds, from the reader's index.
struct SessionRecordInfo {
  uint64_t offset = 0;  // of the record's size field in the file
  uint32_t payload_bytes = 0;
  Duration time{0};  // since the start of the recording
  protocol::MessageId id{};
  std::optional<protocol::VideoMode> video_mode;  // of a VideoFrame
};

// Reads a session file: the header, an index of every record, and records by index.
class SessionReader {
 public:
  SessionReader() = default;
  ~SessionReader();
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  // Opens path, checks the header and indexes the records up to the end of the file or the first
  // cut or corrupt one (problem() says which). Returns false with error() set when the file
  // cannot be read, is not a session, or holds another protocol version's messages.
  bool Open(const std::string& path);

  const SessionHeader& header() const { return header_; }
  const std::vector<SessionRecordInfo>& records() const { return records_; }
  // Time of the last good record; zero for an empty session.
  Duration duration() const { return records_.empty() ? Duration{0} : records_.back().time; }
  // Why indexing stopped before the end of the file, with the bad record's offset; "" when the
  // whole file was read.
  const std::string& problem() const { return problem_; }
  std::optional<uint64_t> problem_offset() const { return problem_offset_; }
  const std::string& error() const { return error_; }

  // Returns record i decoded, or nothing with error() set when it cannot be read again.
  std::optional<protocol::Message> Read(size_t i);
  // Returns the index of the first record later than time (records().size() when none is).
  size_t FirstAfter(Duration time) const;

 private:
  void Index(uint64_t offset, uint64_t file_bytes);
  bool ReadAt(uint64_t offset, uint8_t* out, size_t size);

  std::FILE* file_ = nullptr;
  SessionHeader header_;
  std::vector<SessionRecordInfo> records_;
  std::vector<uint8_t> payload_;
  std::string problem_;
  std::optional<uint64_t> problem_offset_;
  std::string error_;
};

}  // namespace kestrel::ocu::model
