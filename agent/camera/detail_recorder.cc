#include "agent/camera/detail_recorder.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "agent/camera/frame_encoder.h"

namespace kestrel::agent::camera {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;  // keeps the fields in the order written, for readers

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

std::string ErrnoText() { return std::strerror(errno); }

// Writes all of data to fd; returns an empty string or the system's error.
std::string WriteAll(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return ErrnoText();
    }
    if (n == 0) return "write wrote nothing";
    p += n;
    size -= static_cast<size_t>(n);
  }
  return "";
}

// Writes bytes to a new file at path (fsynced when sync); returns an empty string or what failed.
// A file cut short is removed.
std::string WriteFile(const std::string& path, const std::vector<uint8_t>& bytes, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create " + Quoted(path) + ": " + ErrnoText();
  std::string problem = WriteAll(fd, bytes.data(), bytes.size());
  if (problem.empty() && sync && ::fsync(fd) != 0) problem = "fsync: " + ErrnoText();
  if (::close(fd) != 0 && problem.empty()) problem = "close: " + ErrnoText();
  if (problem.empty()) return "";
  ::unlink(path.c_str());
  return "writing " + Quoted(path) + " failed: " + problem;
}

// Thrown inside the parser only, to carry the first problem out to the caller's error string.
struct ParseError {
  std::string what;
};

const Json& Field(const Json& object, const std::string& where, const char* key) {
  if (!object.is_object()) throw ParseError{where + " is not an object"};
  const auto it = object.find(key);
  if (it == object.end()) throw ParseError{"field " + where + key + " is missing"};
  return *it;
}

double GetDouble(const Json& object, const std::string& where, const char* key) {
  const Json& v = Field(object, where, key);
  // nlohmann writes NaN and infinities as null; read them back as NaN rather than fail the line.
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) throw ParseError{"field " + where + key + " is not a number"};
  return v.get<double>();
}

bool GetBool(const Json& object, const std::string& where, const char* key) {
  const Json& v = Field(object, where, key);
  if (!v.is_boolean()) throw ParseError{"field " + where + key + " is not true or false"};
  return v.get<bool>();
}

template <typename T>
T GetInteger(const Json& object, const std::string& where, const char* key) {
  const Json& v = Field(object, where, key);
  const std::string name = "field " + where + key;
  if (!v.is_number_integer()) throw ParseError{name + " is not an integer"};
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(std::numeric_limits<T>::max())) {
      throw ParseError{name + " is out of range"};
    }
    return static_cast<T>(u);
  }
  const int64_t i = v.get<int64_t>();
  if (i < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
      (i > 0 && static_cast<uint64_t>(i) > static_cast<uint64_t>(std::numeric_limits<T>::max()))) {
    throw ParseError{name + " is out of range"};
  }
  return static_cast<T>(i);
}

std::string GetString(const Json& object, const std::string& where, const char* key) {
  const Json& v = Field(object, where, key);
  if (!v.is_string()) throw ParseError{"field " + where + key + " is not a string"};
  return v.get<std::string>();
}

// Returns the n numbers of the array field key.
std::vector<double> GetNumbers(const Json& object, const std::string& where, const char* key,
                               size_t n) {
  const Json& v = Field(object, where, key);
  const std::string name = "field " + where + key;
  if (!v.is_array() || v.size() != n) {
    throw ParseError{name + " is not an array of " + std::to_string(n) + " numbers"};
  }
  std::vector<double> out;
  for (const Json& e : v) {
    if (!e.is_number()) throw ParseError{name + " holds a value that is not a number"};
    out.push_back(e.get<double>());
  }
  return out;
}

FrameMetadata ParseMetadata(const Json& j) {
  FrameMetadata m;
  m.frame_id = GetInteger<uint64_t>(j, "", "frame_id");
  m.capture_time = Time(GetInteger<int64_t>(j, "", "capture_time_ns"));
  const std::string mode = GetString(j, "", "mode");
  if (mode == FrameModeName(FrameMode::kDetail)) {
    m.mode = FrameMode::kDetail;
  } else if (mode == FrameModeName(FrameMode::kOverview)) {
    m.mode = FrameMode::kOverview;
  } else {
    throw ParseError{"field mode is " + Quoted(mode) + ", not 'overview' or 'detail'"};
  }
  const Json& pose = Field(j, "", "pose");
  m.pose_valid = GetBool(pose, "pose.", "valid");
  const std::vector<double> p = GetNumbers(pose, "pose.", "camera_position_world_m", 3);
  m.camera_position_world_m = Eigen::Vector3d(p[0], p[1], p[2]);
  const std::vector<double> q = GetNumbers(pose, "pose.", "world_R_camera_wxyz", 4);
  m.world_R_camera = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  const Json& r = Field(j, "", "readout");
  m.readout.offset_x_px = GetInteger<int>(r, "readout.", "offset_x_px");
  m.readout.offset_y_px = GetInteger<int>(r, "readout.", "offset_y_px");
  m.readout.width_px = GetInteger<int>(r, "readout.", "width_px");
  m.readout.height_px = GetInteger<int>(r, "readout.", "height_px");
  m.readout.binning_h = GetInteger<int>(r, "readout.", "binning_h");
  m.readout.binning_v = GetInteger<int>(r, "readout.", "binning_v");
  m.exposure_us = GetDouble(j, "", "exposure_us");
  m.gain_db = GetDouble(j, "", "gain_db");
  const Json& s = Field(j, "", "stabilization");
  m.stabilization_shift_x_px = GetDouble(s, "stabilization.", "shift_x_px");
  m.stabilization_shift_y_px = GetDouble(s, "stabilization.", "shift_y_px");
  m.stabilization_score = GetDouble(s, "stabilization.", "score");
  m.stabilization_reset = GetBool(s, "stabilization.", "reset");
  m.object_id = GetInteger<uint32_t>(j, "", "object_id");
  m.width_px = GetInteger<int>(j, "", "width_px");
  m.height_px = GetInteger<int>(j, "", "height_px");
  m.channels = GetInteger<int>(j, "", "channels");
  return m;
}

}  // namespace

std::string CheckDetailRecorderOptions(const DetailRecorderOptions& options) {
  if (options.archive_dir.empty()) return "detail recorder: archive_dir is empty";
  if (options.png_compression_level < 0 || options.png_compression_level > 9) {
    return "detail recorder: png_compression_level is " +
           std::to_string(options.png_compression_level) + ", must be in 0..9";
  }
  return "";
}

std::string DetailImageFileName(uint64_t sequence, bool still) {
  char name[64];
  std::snprintf(name, sizeof(name), "detail_%06llu%s.png",
                static_cast<unsigned long long>(sequence), still ? "_still" : "");
  return name;
}

std::string RecordedFrameToJson(const RecordedFrame& record) {
  const FrameMetadata& m = record.metadata;
  const Eigen::Vector3d& p = m.camera_position_world_m;
  const Eigen::Quaterniond& q = m.world_R_camera;
  const geometry::SensorReadout& r = m.readout;
  Json j;
  j["image_file"] = record.image_file;
  j["still"] = record.still;
  j["frame_id"] = m.frame_id;
  j["capture_time_ns"] = static_cast<int64_t>(m.capture_time.count());
  j["mode"] = FrameModeName(m.mode);
  j["pose"] = {{"valid", m.pose_valid},
               {"camera_position_world_m", {p.x(), p.y(), p.z()}},
               {"world_R_camera_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
  j["readout"] = {{"offset_x_px", r.offset_x_px}, {"offset_y_px", r.offset_y_px},
                  {"width_px", r.width_px},       {"height_px", r.height_px},
                  {"binning_h", r.binning_h},     {"binning_v", r.binning_v}};
  j["exposure_us"] = m.exposure_us;
  j["gain_db"] = m.gain_db;
  j["stabilization"] = {{"shift_x_px", m.stabilization_shift_x_px},
                        {"shift_y_px", m.stabilization_shift_y_px},
                        {"score", m.stabilization_score},
                        {"reset", m.stabilization_reset}};
  j["object_id"] = m.object_id;
  j["width_px"] = m.width_px;
  j["height_px"] = m.height_px;
  j["channels"] = m.channels;
  return j.dump();
}

std::optional<RecordedFrame> ParseRecordedFrame(const std::string& json_line, std::string* error) {
  const Json j = Json::parse(json_line, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    *error = "not valid JSON";
    return std::nullopt;
  }
  try {
    RecordedFrame record;
    record.image_file = GetString(j, "", "image_file");
    // The name is joined to the session folder by readers; never let it point elsewhere.
    if (record.image_file.empty() || record.image_file.find('/') != std::string::npos ||
        record.image_file == "." || record.image_file == "..") {
      throw ParseError{"field image_file " + Quoted(record.image_file) +
                       " is not a plain file name"};
    }
    record.still = GetBool(j, "", "still");
    record.metadata = ParseMetadata(j);
    return record;
  } catch (const ParseError& e) {
    *error = e.what;
    return std::nullopt;
  }
}

std::optional<std::vector<RecordedFrame>> ReadSessionIndex(const std::string& session_dir,
                                                           std::string* error) {
  const std::string path = (fs::path(session_dir) / kSessionIndexFile).string();
  std::ifstream in(path);
  if (!in) {
    *error = "cannot open " + Quoted(path) + ": " + ErrnoText();
    return std::nullopt;
  }
  std::vector<RecordedFrame> records;
  std::string line;
  for (int line_number = 1; std::getline(in, line); ++line_number) {
    std::string problem;
    std::optional<RecordedFrame> record = ParseRecordedFrame(line, &problem);
    if (!record) {
      *error = path + ":" + std::to_string(line_number) + ": " + problem;
      return std::nullopt;
    }
    records.push_back(std::move(*record));
  }
  if (in.bad()) {
    *error = "reading " + Quoted(path) + " failed: " + ErrnoText();
    return std::nullopt;
  }
  return records;
}

DetailRecorder::DetailRecorder(const DetailRecorderOptions& options) : options_(options) {
  const std::string problem = CheckDetailRecorderOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

DetailRecorder::~DetailRecorder() { Stop(); }

std::string DetailRecorder::Start(const std::string& session_name) {
  if (recording()) return "detail recorder: already recording into " + Quoted(session_dir_);
  if (session_name.empty() || session_name == "." || session_name == ".." ||
      session_name.find('/') != std::string::npos) {
    return "detail recorder: session name " + Quoted(session_name) + " is not a plain folder name";
  }
  const fs::path dir = fs::path(options_.archive_dir) / session_name;
  std::error_code ec;
  fs::create_directories(options_.archive_dir, ec);
  if (ec) {
    return "detail recorder: cannot create archive folder " + Quoted(options_.archive_dir) + ": " +
           ec.message();
  }
  // A session never adds to an earlier one: its index and names would collide.
  if (!fs::create_directory(dir, ec)) {
    return "detail recorder: cannot create session folder " + Quoted(dir.string()) + ": " +
           (ec ? ec.message() : "it exists already");
  }
  const std::string index_path = (dir / kSessionIndexFile).string();
  const int fd =
      ::open(index_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    return "detail recorder: cannot create index " + Quoted(index_path) + ": " + ErrnoText();
  }
  index_fd_ = fd;
  index_size_bytes_ = 0;
  session_dir_ = dir.string();
  sequence_ = 0;
  still_pending_ = false;
  return "";
}

std::string DetailRecorder::Stop() {
  if (!recording()) return "";
  std::string problem;
  if (::close(index_fd_) != 0) {
    problem =
        "detail recorder: closing the index of " + Quoted(session_dir_) + " failed: " + ErrnoText();
    ++stats_.write_failures;
    stats_.last_error = problem;
  }
  index_fd_ = -1;
  session_dir_.clear();
  still_pending_ = false;
  return problem;
}

std::string DetailRecorder::RequestStill() {
  if (!recording()) return "detail recorder: cannot capture a still, not recording";
  still_pending_ = true;
  return "";
}

DetailWriteResult DetailRecorder::Reject(const std::string& error) {
  ++stats_.rejected;
  stats_.last_error = "detail recorder: " + error;
  DetailWriteResult result;
  result.error = stats_.last_error;
  return result;
}

DetailWriteResult DetailRecorder::Fail(const std::string& error) {
  ++stats_.write_failures;
  stats_.last_error = "detail recorder: frame not archived: " + error;
  DetailWriteResult result;
  result.error = stats_.last_error;
  return result;
}

DetailWriteResult DetailRecorder::Write(const Image& image, const FrameMetadata& metadata) {
  const std::string frame = "frame " + std::to_string(metadata.frame_id);
  if (!recording()) return Reject(frame + " refused: not recording");
  if (metadata.mode != FrameMode::kDetail) {
    return Reject(frame + " refused: it is not a detail frame");
  }
  const std::string problem = CheckImageMatches(image, metadata);
  if (!problem.empty()) return Reject(frame + " refused: " + problem);

  std::error_code ec;
  const fs::space_info space = fs::space(session_dir_, ec);
  // A failed query is not a verdict: the write below then reports the real error, if any.
  if (!ec && space.available < options_.min_free_space_bytes) {
    return Fail(frame + ": disk nearly full: " + std::to_string(space.available >> 20) +
                " MiB free under " + Quoted(session_dir_) + ", below the reserve of " +
                std::to_string(options_.min_free_space_bytes >> 20) + " MiB");
  }
  std::string encode_error;
  const std::optional<std::vector<uint8_t>> png =
      EncodePng(image, options_.png_compression_level, &encode_error);
  if (!png) return Fail(frame + ": " + encode_error);

  RecordedFrame record;
  record.still = still_pending_;
  record.image_file = DetailImageFileName(++sequence_, record.still);
  record.metadata = metadata;
  const std::string image_path = (fs::path(session_dir_) / record.image_file).string();
  const std::string write_error = WriteFile(image_path, *png, options_.sync_each_frame);
  if (!write_error.empty()) return Fail(frame + ": " + write_error);

  const std::string line = RecordedFrameToJson(record) + "\n";
  std::string index_error = WriteAll(index_fd_, line.data(), line.size());
  if (index_error.empty() && options_.sync_each_frame && ::fsync(index_fd_) != 0) {
    index_error = "fsync: " + ErrnoText();
  }
  if (!index_error.empty()) {
    // Cuts a partial line, which would corrupt the next one, and the PNG it no longer lists.
    const bool cut = ::ftruncate(index_fd_, static_cast<off_t>(index_size_bytes_)) == 0;
    ::unlink(image_path.c_str());
    return Fail(frame + ": appending to the index of " + Quoted(session_dir_) +
                " failed: " + index_error + (cut ? "" : " (and cutting the partial line failed)"));
  }
  index_size_bytes_ += line.size();

  ++stats_.frames_written;
  stats_.bytes_written += png->size() + line.size();
  if (record.still) {
    ++stats_.stills_written;
    still_pending_ = false;
  }
  DetailWriteResult result;
  result.ok = true;
  result.still = record.still;
  result.image_path = image_path;
  return result;
}

}  // namespace kestrel::agent::camera
