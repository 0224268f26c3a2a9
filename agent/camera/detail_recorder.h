#pragma once
// The onboard archive of detail frames (single-camera-interleaved-inspection.md, §3.5: the detail
// images are the inspection product). The link drops late frames and JPEG loses detail, so every
// detail frame is also written here losslessly: a PNG per frame in a session folder, and one
// JSON-lines index per session (index.jsonl) holding each frame's metadata. The index is the
// source of truth: a PNG it does not list (a write cut short) is not part of the archive.
//
// Writes are synchronous (a 600 × 480 RGB PNG costs a few ms plus the fsync), so the caller runs
// the recorder on a worker thread. It is not thread-safe: one thread owns it, and the operator's
// still requests go through that thread's queue with the frames, so "the next detail frame" means
// the next one in pipeline order. Disk errors never throw: each is returned, counted, and kept as
// the last error.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/camera/camera_frame.h"
#include "agent/camera/frame_metadata.h"

namespace kestrel::agent::camera {

struct DetailRecorderOptions {
  std::string archive_dir;        // sessions are folders in here; created when missing
  int png_compression_level = 1;  // zlib 0..9; 1 is fast on the board and still lossless
  // A frame is refused while the archive's file system has less free space than this, so the
  // recorder never fills the disk the agent's logs live on.
  uint64_t min_free_space_bytes = 200ull * 1024 * 1024;
  bool sync_each_frame = true;  // fsync the PNG and the index, so a crash keeps what was written
};

// Returns an empty string when options are usable, else what is wrong.
std::string CheckDetailRecorderOptions(const DetailRecorderOptions& options);

// The name of a session's index file, in its folder.
inline constexpr char kSessionIndexFile[] = "index.jsonl";

// One line of the index: a recorded frame.
struct RecordedFrame {
  std::string image_file;  // the PNG's name, in the session folder
  bool still = false;      // the operator's "capture still"
  FrameMetadata metadata;
};

// Returns the PNG file name of the sequence-th frame of a session (1-based), e.g.
// "detail_000001.png", or "detail_000001_still.png" for a still.
std::string DetailImageFileName(uint64_t sequence, bool still);

// Returns record as one line of JSON (no newline).
std::string RecordedFrameToJson(const RecordedFrame& record);

// Parses one index line; on malformed JSON, a missing or mistyped field, or an image_file that is
// not a plain file name returns nothing and sets *error to what and where.
std::optional<RecordedFrame> ParseRecordedFrame(const std::string& json_line, std::string* error);

// Reads the index of the session folder session_dir; errors name the file and line number.
std::optional<std::vector<RecordedFrame>> ReadSessionIndex(const std::string& session_dir,
                                                           std::string* error);

// What became of one Write.
struct DetailWriteResult {
  bool ok = false;
  bool still = false;      // the frame was written as the requested still
  std::string image_path;  // the PNG written, when ok
  std::string error;       // what went wrong, when not ok
};

struct DetailRecorderStats {
  uint64_t frames_written = 0;
  uint64_t stills_written = 0;
  uint64_t bytes_written = 0;   // PNG and index bytes
  uint64_t write_failures = 0;  // disk or encoder errors: the frame is not in the archive
  uint64_t rejected = 0;        // not recording, not a detail frame, or a malformed image
  std::string last_error;       // the latest failure or rejection, empty if none
};

class DetailRecorder {
 public:
  // Keeps a copy of options; throws std::invalid_argument with CheckDetailRecorderOptions'
  // message when they are invalid.
  explicit DetailRecorder(const DetailRecorderOptions& options);
  // Stops a running session.
  ~DetailRecorder();

  DetailRecorder(const DetailRecorder&) = delete;
  DetailRecorder& operator=(const DetailRecorder&) = delete;

  // Starts recording into the new folder archive_dir/session_name (a plain name, e.g. the start
  // time); returns an empty string, or why not: already recording, a bad name, a folder that
  // exists already or cannot be created, or an index that cannot be opened.
  std::string Start(const std::string& session_name);

  // Stops recording and closes the index; returns an empty string, or the error closing it.
  std::string Stop();

  // Returns whether a session is open.
  bool recording() const { return index_fd_ >= 0; }

  // Returns the open session's folder, empty when not recording.
  const std::string& session_dir() const { return session_dir_; }

  // Marks the next detail frame written successfully as a still; returns an empty string, or why
  // not (not recording). Requests before that frame count as one.
  std::string RequestStill();

  // Returns whether a still is requested and not yet written.
  bool still_pending() const { return still_pending_; }

  // Writes image losslessly with metadata into the session, synchronously; a failure is returned,
  // counted and kept in stats().last_error, and leaves the archive as it was.
  DetailWriteResult Write(const Image& image, const FrameMetadata& metadata);

  // Returns the counters since construction.
  const DetailRecorderStats& stats() const { return stats_; }

 private:
  // Counts and returns a rejected frame.
  DetailWriteResult Reject(const std::string& error);
  // Counts and returns a failed write.
  DetailWriteResult Fail(const std::string& error);

  const DetailRecorderOptions options_;
  std::string session_dir_;
  int index_fd_ = -1;
  uint64_t index_size_bytes_ = 0;  // what the index holds in whole lines, to cut a partial one
  uint64_t sequence_ = 0;          // frames attempted in this session
  bool still_pending_ = false;
  DetailRecorderStats stats_;
};

}  // namespace kestrel::agent::camera
