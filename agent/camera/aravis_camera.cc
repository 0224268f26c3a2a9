#include "agent/camera/aravis_camera.h"

#include <arv.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

namespace kestrel::agent::camera {

namespace {

using Clock = std::chrono::steady_clock;

ArvPixelFormat ToArv(PixelFormat f) {
  switch (f) {
    case PixelFormat::kMono8:
      return ARV_PIXEL_FORMAT_MONO_8;
    case PixelFormat::kBayerRG8:
      return ARV_PIXEL_FORMAT_BAYER_RG_8;
    case PixelFormat::kRgb8:
      return ARV_PIXEL_FORMAT_RGB_8_PACKED;
  }
  return 0;
}

bool KnownFormat(PixelFormat f) {
  return f == PixelFormat::kMono8 || f == PixelFormat::kBayerRG8 || f == PixelFormat::kRgb8;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Errors that mean the device no longer answers, as opposed to a refused value.
bool DeviceGone(const GError* err) {
  if (err == nullptr || err->domain != ARV_DEVICE_ERROR) return false;
  return err->code == ARV_DEVICE_ERROR_TIMEOUT || err->code == ARV_DEVICE_ERROR_TRANSFER_ERROR ||
         err->code == ARV_DEVICE_ERROR_NOT_CONNECTED || err->code == ARV_DEVICE_ERROR_NOT_FOUND;
}

// Takes *err: returns "" when it is null, else "what: message" (and whether the device is gone).
std::string Take(GError** err, const std::string& what, bool* gone = nullptr) {
  if (*err == nullptr) return "";
  std::string m = what + ": " + (*err)->message;
  if (gone != nullptr && DeviceGone(*err)) *gone = true;
  g_clear_error(err);
  return m;
}

std::string Str(const char* s) { return s != nullptr ? s : ""; }

// The readout as the camera is told it: SFNC offsets count binned pixels, so the AOI's offsets
// go down to the binning grid.
CameraSettings OnBinningGrid(CameraSettings s) {
  s.readout.offset_x_px -= s.readout.offset_x_px % s.readout.binning_h;
  s.readout.offset_y_px -= s.readout.offset_y_px % s.readout.binning_v;
  return s;
}

std::string CheckSettings(const CameraSettings& s) {
  const geometry::SensorReadout& r = s.readout;
  if (r.binning_h < 1 || r.binning_v < 1 || r.binning_h > 64 || r.binning_v > 64)
    return "binning " + std::to_string(r.binning_h) + " x " + std::to_string(r.binning_v) +
           " is not in 1..64";
  if (r.width_px <= 0 || r.height_px <= 0)
    return "the AOI " + std::to_string(r.width_px) + " x " + std::to_string(r.height_px) +
           " px is empty";
  if (r.offset_x_px < 0 || r.offset_y_px < 0)
    return "the AOI offset (" + std::to_string(r.offset_x_px) + ", " +
           std::to_string(r.offset_y_px) + ") px is negative";
  if (r.width_px % r.binning_h != 0 || r.height_px % r.binning_v != 0)
    return "the AOI " + std::to_string(r.width_px) + " x " + std::to_string(r.height_px) +
           " px is not a multiple of the binning " + std::to_string(r.binning_h) + " x " +
           std::to_string(r.binning_v);
  if (!KnownFormat(s.format))
    return "pixel format " + std::to_string(static_cast<int>(s.format)) + " is unknown";
  if (!(std::isfinite(s.exposure_us) && s.exposure_us > 0))
    return "exposure " + Num(s.exposure_us) + " us is not a positive number";
  if (!std::isfinite(s.gain_db)) return "gain " + Num(s.gain_db) + " dB is not a number";
  return "";
}

// Buffers carry their allocated size: the in-process fake reports 0 bytes received with a custom
// fill, and Aravis has no getter for the allocation.
ArvBuffer* NewBuffer(size_t bytes) {
  return arv_buffer_new_full(bytes, nullptr, GSIZE_TO_POINTER(bytes), nullptr);
}
size_t AllocatedBytes(ArvBuffer* b) { return GPOINTER_TO_SIZE(arv_buffer_get_user_data(b)); }

const char* StatusName(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "success";
    case ARV_BUFFER_STATUS_CLEARED:
      return "cleared";
    case ARV_BUFFER_STATUS_TIMEOUT:
      return "timeout";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong packet id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "size mismatch";
    case ARV_BUFFER_STATUS_FILLING:
      return "filling";
    case ARV_BUFFER_STATUS_ABORTED:
      return "aborted";
    default:
      return "unknown";
  }
}

}  // namespace

std::string CheckOptions(const AravisCameraOptions& o) {
  if (o.buffer_count < 2 || o.buffer_count > 64)
    return "buffer_count " + std::to_string(o.buffer_count) + " is not in 2..64";
  if (!(std::isfinite(o.frame_rate_hz) && o.frame_rate_hz >= 0))
    return "frame_rate_hz " + Num(o.frame_rate_hz) + " is not ≥ 0";
  if (o.gv_packet_size_bytes != 0 &&
      (o.gv_packet_size_bytes < 576 || o.gv_packet_size_bytes > 65000))
    return "gv_packet_size_bytes " + std::to_string(o.gv_packet_size_bytes) +
           " is not 0 or in 576..65000";
  if (o.gv_socket_buffer_bytes < 65536)
    return "gv_socket_buffer_bytes " + std::to_string(o.gv_socket_buffer_bytes) +
           " is below 64 KiB";
  if (!(std::isfinite(o.grab_backstop_s) && o.grab_backstop_s >= 0))
    return "grab_backstop_s " + Num(o.grab_backstop_s) + " is not ≥ 0";
  if (o.lost_after_timeouts < 1)
    return "lost_after_timeouts " + std::to_string(o.lost_after_timeouts) + " is not ≥ 1";
  if (!(std::isfinite(o.retry_interval_s) && o.retry_interval_s > 0))
    return "retry_interval_s " + Num(o.retry_interval_s) + " is not > 0";
  if (!(std::isfinite(o.max_retry_interval_s) && o.max_retry_interval_s >= o.retry_interval_s))
    return "max_retry_interval_s " + Num(o.max_retry_interval_s) + " is not ≥ retry_interval_s";
  return "";
}

struct AravisCamera::Impl {
  explicit Impl(const AravisCameraOptions& o) : options(o) {}

  const AravisCameraOptions options;
  std::string device_id;  // what a lost camera is re-opened by
  bool adopted = false;   // the camera object is kept across a loss
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  gulong lost_handler = 0;
  std::atomic<bool> control_lost{false};  // set on Aravis's heartbeat thread
  CameraInfo info;
  bool connected = false;
  bool acquiring = false;
  std::optional<CameraSettings> settings;  // in force, on the binning grid

  size_t buffer_bytes = 0;        // size of the buffers kept in the pool
  int live_buffers = 0;           // buffers owned by the stream or being read
  int64_t settings_since_ns = 0;  // frames exposed earlier are stale
  uint64_t frames_taken = 0;      // complete frames off the stream: delivered, dropped, flushed

  void CountTaken(ArvBuffer* b) {
    if (arv_buffer_get_status(b) == ARV_BUFFER_STATUS_SUCCESS) ++frames_taken;
  }
  int64_t newest_timestamp_ns = 0;
  // The in-process fake ignores AcquisitionStop (STACK.md), so a frame may be filling while the
  // registers change: without the camera's clock, the first frame after a write is dropped when
  // it is the one after the newest seen (its fill may have begun before the write) or when none
  // was seen since the stream began. With the clock (the twin), timestamps tell: the twin stamps
  // such a frame before the change.
  bool free_running = false;
  bool seen_raw_id = false;
  uint64_t newest_raw_id = 0;
  bool guard_first_frame = false;
  bool guarded_id_known = false;
  uint64_t guarded_raw_id = 0;
  int consecutive_timeouts = 0;

  bool have_raw_id = false;
  uint64_t last_raw_id = 0;
  uint64_t last_frame_id = 0;

  std::string lost_reason;
  Clock::time_point lost_at{};
  Clock::time_point next_retry{};
  double retry_interval_s = 0;
  int retry_attempts = 0;

  CameraDeviceStats stats;
  std::vector<DeviceEvent> events;

  static void OnControlLost(ArvDevice*, gpointer self) {
    static_cast<Impl*>(self)->control_lost = true;
  }

  // Sets up camera (which this holds a reference to) for streaming: range checks, GigE transport
  // options, the info, the stream and its buffers.
  std::string Connect() {
    GError* err = nullptr;
    arv_camera_set_range_check_policy(camera, ARV_RANGE_CHECK_POLICY_ENABLE);
    const bool gv = arv_camera_is_gv_device(camera);
    if (gv) {
      // Loopback and many NICs deliver nothing through the packet socket (STACK.md); the packet
      // size must be settled before the stream exists.
      arv_camera_gv_set_stream_options(camera, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
      if (options.gv_packet_size_bytes > 0) {
        arv_camera_gv_set_packet_size(camera, options.gv_packet_size_bytes, &err);
      } else {
        arv_camera_gv_auto_packet_size(camera, &err);
      }
      if (std::string e = Take(&err, "cannot set the GigE packet size"); !e.empty()) return e;
    }
    if (options.frame_rate_hz > 0) {
      arv_camera_set_frame_rate(camera, options.frame_rate_hz, &err);
      if (std::string e =
              Take(&err, "the camera refused frame rate " + Num(options.frame_rate_hz) + " Hz");
          !e.empty())
        return e;
    }

    CameraInfo i;
    i.device_id = device_id;
    i.vendor = Str(arv_camera_get_vendor_name(camera, &err));
    g_clear_error(&err);
    i.model = Str(arv_camera_get_model_name(camera, &err));
    g_clear_error(&err);
    i.serial = Str(arv_camera_get_device_serial_number(camera, &err));
    g_clear_error(&err);
    ArvDevice* device = arv_camera_get_device(camera);
    i.transport = gv                                ? "GigE Vision"
                  : arv_camera_is_uv_device(camera) ? "USB3 Vision"
                  : ARV_IS_FAKE_DEVICE(device)      ? "in-process fake"
                                                    : G_OBJECT_TYPE_NAME(device);
    arv_camera_get_sensor_size(camera, &i.sensor_width_px, &i.sensor_height_px, &err);
    if (std::string e = Take(&err, "cannot read the sensor size"); !e.empty()) return e;
    info = i;

    stream = arv_camera_create_stream(camera, nullptr, nullptr, &err);
    if (stream == nullptr) {
      std::string e = Take(&err, "cannot create the stream");
      return e.empty() ? "cannot create the stream" : e;
    }
    if (ARV_IS_GV_STREAM(stream)) {
      g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                   options.gv_socket_buffer_bytes, nullptr);
    }
    control_lost = false;
    if (g_signal_lookup("control-lost", G_OBJECT_TYPE(device)) != 0) {
      lost_handler =
          g_signal_connect(device, "control-lost", G_CALLBACK(&Impl::OnControlLost), this);
    }
    const guint payload = arv_camera_get_payload(camera, &err);
    g_clear_error(&err);
    buffer_bytes = 0;
    live_buffers = 0;
    EnsureBuffers(std::max<size_t>(payload, 1));
    acquiring = false;
    consecutive_timeouts = 0;
    have_raw_id = false;
    free_running = ARV_IS_FAKE_DEVICE(device);
    seen_raw_id = false;
    guard_first_frame = false;
    return "";
  }

  // Drops the stream (and the camera unless adopted); device_gone skips talking to the camera.
  void Release(bool device_gone) {
    if (camera != nullptr && acquiring && !device_gone) {
      GError* err = nullptr;
      arv_camera_stop_acquisition(camera, &err);
      g_clear_error(&err);
    }
    acquiring = false;
    if (lost_handler != 0 && camera != nullptr) {
      g_signal_handler_disconnect(arv_camera_get_device(camera), lost_handler);
    }
    lost_handler = 0;
    if (stream != nullptr) g_object_unref(stream);  // joins its thread, frees its buffers
    stream = nullptr;
    live_buffers = 0;
    buffer_bytes = 0;
    if (!adopted && camera != nullptr) {
      g_object_unref(camera);
      camera = nullptr;
    }
  }

  // Makes the pool hold buffer_count buffers of at least payload bytes; smaller ones are freed as
  // they come back.
  void EnsureBuffers(size_t payload) {
    if (payload > buffer_bytes) {
      buffer_bytes = payload;
      for (int k = 0; k < options.buffer_count; ++k) {
        arv_stream_push_buffer(stream, NewBuffer(buffer_bytes));
        ++live_buffers;
      }
    }
    while (live_buffers < options.buffer_count) {
      arv_stream_push_buffer(stream, NewBuffer(buffer_bytes));
      ++live_buffers;
    }
  }

  // Gives a popped buffer back to the stream, or frees it when it is too small now.
  void Recycle(ArvBuffer* b) {
    if (AllocatedBytes(b) < buffer_bytes) {
      g_object_unref(b);
      --live_buffers;
      EnsureBuffers(buffer_bytes);
      return;
    }
    arv_stream_push_buffer(stream, b);
  }

  // Keeps the newest timestamp and frame id among the complete frames seen.
  void Note(ArvBuffer* b) {
    if (arv_buffer_get_status(b) != ARV_BUFFER_STATUS_SUCCESS) return;
    newest_timestamp_ns =
        std::max(newest_timestamp_ns, static_cast<int64_t>(arv_buffer_get_timestamp(b)));
    newest_raw_id = arv_buffer_get_frame_id(b);
    seen_raw_id = true;
  }

  // Drops every frame already queued: each was at least partly taken before the settings now
  // being written.
  void Flush() {
    while (ArvBuffer* b = arv_stream_try_pop_buffer(stream)) {
      CountTaken(b);
      Note(b);
      ++stats.dropped_flushed;
      Recycle(b);
    }
  }

  // Writes target to the camera; previous = the settings the registers hold (nothing: unknown, so
  // write all). Returns "" or the first refusal; *gone when the device stopped answering.
  std::string Write(const CameraSettings& target, const std::optional<CameraSettings>& previous,
                    bool* gone) {
    GError* err = nullptr;
    const geometry::SensorReadout& r = target.readout;
    const bool geometry = !previous || previous->readout != r || previous->format != target.format;
    // Without the camera's clock nothing tells an in-flight frame from a new one: restart.
    const bool restart = geometry || !options.camera_now;
    if (restart && acquiring) {
      arv_camera_stop_acquisition(camera, &err);
      if (std::string e = Take(&err, "cannot stop the acquisition", gone); !e.empty()) return e;
      acquiring = false;
    }
    Flush();
    if (!previous || previous->exposure_us != target.exposure_us) {
      arv_camera_set_exposure_time(camera, target.exposure_us, &err);
      if (std::string e =
              Take(&err, "the camera refused exposure " + Num(target.exposure_us) + " us", gone);
          !e.empty())
        return e;
    }
    if (!previous || previous->gain_db != target.gain_db) {
      arv_camera_set_gain(camera, target.gain_db, &err);
      if (std::string e =
              Take(&err, "the camera refused gain " + Num(target.gain_db) + " dB", gone);
          !e.empty())
        return e;
    }
    if (geometry) {
      const int bw = r.width_px / r.binning_h, bh = r.height_px / r.binning_v;
      const int bx = r.offset_x_px / r.binning_h, by = r.offset_y_px / r.binning_v;
      const std::string aoi = std::to_string(r.width_px) + " x " + std::to_string(r.height_px) +
                              " px at (" + std::to_string(r.offset_x_px) + ", " +
                              std::to_string(r.offset_y_px) + ")";
      const bool offsets = arv_camera_is_region_offset_available(camera, &err);
      g_clear_error(&err);
      if (!offsets && (bx != 0 || by != 0)) return "the camera has no AOI offsets: " + aoi;
      // Offsets 0 first so that neither the binning nor the size can push the AOI off the sensor.
      if (offsets) {
        arv_camera_set_integer(camera, "OffsetX", 0, &err);
        if (err == nullptr) arv_camera_set_integer(camera, "OffsetY", 0, &err);
        if (std::string e = Take(&err, "cannot reset the AOI offsets", gone); !e.empty()) return e;
      }
      const bool binning = arv_camera_is_binning_available(camera, &err);
      g_clear_error(&err);
      if (binning) {
        arv_camera_set_binning(camera, r.binning_h, r.binning_v, &err);
        if (std::string e = Take(&err,
                                 "the camera refused binning " + std::to_string(r.binning_h) +
                                     " x " + std::to_string(r.binning_v),
                                 gone);
            !e.empty())
          return e;
      } else if (r.binning_h != 1 || r.binning_v != 1) {
        return "the camera has no binning (asked for " + std::to_string(r.binning_h) + " x " +
               std::to_string(r.binning_v) + ")";
      }
      arv_camera_set_integer(camera, "Width", bw, &err);
      if (err == nullptr) arv_camera_set_integer(camera, "Height", bh, &err);
      if (std::string e = Take(&err,
                               "the camera refused the AOI " + aoi + " (" + std::to_string(bw) +
                                   " x " + std::to_string(bh) + " binned px)",
                               gone);
          !e.empty())
        return e;
      if (offsets) {
        arv_camera_set_integer(camera, "OffsetX", bx, &err);
        if (err == nullptr) arv_camera_set_integer(camera, "OffsetY", by, &err);
        if (std::string e = Take(&err,
                                 "the camera refused the AOI " + aoi + " (offset " +
                                     std::to_string(bx) + ", " + std::to_string(by) + " binned px)",
                                 gone);
            !e.empty())
          return e;
      }
      arv_camera_set_pixel_format(camera, ToArv(target.format), &err);
      if (std::string e =
              Take(&err,
                   std::string("the camera refused pixel format ") + PixelFormatName(target.format),
                   gone);
          !e.empty())
        return e;
      const size_t needed = static_cast<size_t>(bw) * bh * BytesPerPixel(target.format);
      const guint payload = arv_camera_get_payload(camera, &err);
      if (std::string e = Take(&err, "cannot read the payload size", gone); !e.empty()) return e;
      EnsureBuffers(std::max<size_t>(needed, payload));
    }
    Flush();
    settings_since_ns = options.camera_now ? options.camera_now().count() : newest_timestamp_ns + 1;
    if (free_running && !options.camera_now) {
      guard_first_frame = true;
      guarded_id_known = seen_raw_id;
      // The fake's ids are 16 bits and skip 0.
      guarded_raw_id = newest_raw_id % 65535 + 1;
    }
    if (!acquiring) {
      arv_camera_start_acquisition(camera, &err);
      if (std::string e = Take(&err, "cannot start the acquisition", gone); !e.empty()) return e;
      acquiring = true;
    }
    return "";
  }

  // Returns the frame in b when it was exposed with the settings in force, else nothing and counts
  // why.
  std::optional<CameraFrame> Read(ArvBuffer* b) {
    const ArvBufferStatus status = arv_buffer_get_status(b);
    if (status != ARV_BUFFER_STATUS_SUCCESS) {
      ++stats.dropped_bad_status;
      stats.last_error = std::string("dropped a frame with status ") + StatusName(status);
      return std::nullopt;
    }
    Note(b);
    if (guard_first_frame) {
      guard_first_frame = false;
      if (!guarded_id_known || arv_buffer_get_frame_id(b) == guarded_raw_id) {
        ++stats.dropped_before_settings;
        return std::nullopt;
      }
    }
    if (arv_buffer_get_n_parts(b) < 1 ||
        arv_buffer_get_part_data_type(b, 0) != ARV_BUFFER_PART_DATA_TYPE_2D_IMAGE) {
      ++stats.dropped_bad_status;
      stats.last_error = "dropped a buffer that holds no image";
      return std::nullopt;
    }
    const CameraSettings& s = *settings;
    const geometry::SensorReadout& r = s.readout;
    gint x = 0, y = 0, w = 0, h = 0;
    arv_buffer_get_image_region(b, &x, &y, &w, &h);
    if (x != r.offset_x_px / r.binning_h || y != r.offset_y_px / r.binning_v ||
        w != r.readout_width_px() || h != r.readout_height_px() ||
        arv_buffer_get_image_pixel_format(b) != ToArv(s.format)) {
      ++stats.dropped_wrong_settings;
      return std::nullopt;
    }
    const int64_t stamp_ns = static_cast<int64_t>(arv_buffer_get_timestamp(b));
    if (stamp_ns < settings_since_ns) {
      ++stats.dropped_before_settings;
      return std::nullopt;
    }
    gint x_padding = 0, y_padding = 0;
    arv_buffer_get_image_padding(b, &x_padding, &y_padding);
    const size_t row = static_cast<size_t>(w) * BytesPerPixel(s.format);
    const size_t stride = row + static_cast<size_t>(std::max(0, x_padding));
    size_t received = 0;
    const uint8_t* data = static_cast<const uint8_t*>(arv_buffer_get_image_data(b, &received));
    // The in-process fake with a custom fill reports 0 bytes: its frames fill what was allocated.
    const size_t available = received > 0 ? received : AllocatedBytes(b);
    const size_t needed = stride * (h - 1) + row;
    if (data == nullptr || needed > available || needed > AllocatedBytes(b)) {
      ++stats.dropped_bad_status;
      stats.last_error = "dropped a frame of " + std::to_string(available) + " bytes, " +
                         std::to_string(needed) + " needed";
      return std::nullopt;
    }
    CameraFrame f;
    f.frame_id = NextFrameId(arv_buffer_get_frame_id(b));
    f.capture_time = Time(stamp_ns);
    f.settings = s;
    f.raw.width = w;
    f.raw.height = h;
    f.raw.channels = BytesPerPixel(s.format);
    f.raw.data.resize(row * h);
    for (int j = 0; j < h; ++j) std::memcpy(&f.raw.data[row * j], data + stride * j, row);
    return f;
  }

  // The camera's ids are 16 bits on GigE Vision 1 and restart after a reconnect: continue an
  // increasing count across both.
  uint64_t NextFrameId(uint64_t raw) {
    uint64_t step = 1;
    if (have_raw_id) {
      if (raw < 65536 && last_raw_id < 65536) {
        step = (raw + 65536 - last_raw_id) % 65536;
      } else if (raw > last_raw_id) {
        step = raw - last_raw_id;
      }
      step = std::max<uint64_t>(step, 1);
      last_frame_id += step;
    } else {
      last_frame_id = last_frame_id == 0 ? raw : last_frame_id + 1;
    }
    have_raw_id = true;
    last_raw_id = raw;
    return last_frame_id;
  }

  void MarkLost(const std::string& reason) {
    if (!connected) return;
    connected = false;
    ++stats.disconnects;
    lost_reason = reason;
    stats.last_error = "camera lost: " + reason;
    events.push_back({protocol::Severity::kError, "camera lost: " + device_id + ": " + reason +
                                                      "; reconnecting every " +
                                                      Num(options.retry_interval_s) + " s or so"});
    Release(/*device_gone=*/true);
    lost_at = Clock::now();
    retry_interval_s = options.retry_interval_s;
    next_retry = lost_at + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(retry_interval_s));
    retry_attempts = 0;
  }

  // Waits for the next attempt (until deadline at most), then tries to bring the camera back with
  // the settings last in force; returns whether it is connected.
  bool Reconnect(Clock::time_point deadline, std::string* error) {
    if (Clock::now() < next_retry) std::this_thread::sleep_until(std::min(deadline, next_retry));
    const Clock::time_point now = Clock::now();
    if (now < next_retry) {
      *error = "camera lost (" + lost_reason + "); next reconnect attempt in " +
               Num(std::chrono::duration<double>(next_retry - now).count()) + " s";
      return false;
    }
    ++retry_attempts;
    std::string e;
    GError* err = nullptr;
    if (!adopted) {
      camera = arv_camera_new(device_id.c_str(), &err);
      if (camera == nullptr) {
        e = Take(&err, "cannot open '" + device_id + "'");
        if (e.empty()) e = "cannot open '" + device_id + "'";
      }
    }
    if (e.empty()) e = Connect();
    bool gone = false;
    if (e.empty() && settings) {
      e = Write(*settings, std::nullopt, &gone);
      if (!e.empty()) e = "the last settings were refused: " + e;
    }
    if (!e.empty()) {
      Release(/*device_gone=*/true);
      ++stats.reconnect_failures;
      retry_interval_s = std::min(2 * retry_interval_s, options.max_retry_interval_s);
      next_retry = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(retry_interval_s));
      *error = "camera lost (" + lost_reason + "); reconnect attempt " +
               std::to_string(retry_attempts) + " failed: " + e;
      stats.last_error = *error;
      return false;
    }
    connected = true;
    ++stats.reconnects;
    const double down_s = std::chrono::duration<double>(Clock::now() - lost_at).count();
    events.push_back({protocol::Severity::kInfo,
                      "camera back: " + device_id + " after " + Num(std::round(down_s * 10) / 10) +
                          " s and " + std::to_string(retry_attempts) + " attempt(s)" +
                          (settings ? ", settings re-applied" : "")});
    return true;
  }
};

AravisCamera::AravisCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

AravisCamera::~AravisCamera() {
  impl_->Release(/*device_gone=*/!impl_->connected);
  if (impl_->adopted && impl_->camera != nullptr) g_object_unref(impl_->camera);
}

std::unique_ptr<AravisCamera> AravisCamera::Open(const std::string& device_id,
                                                 const AravisCameraOptions& options,
                                                 std::string* error) {
  std::string local;
  if (error == nullptr) error = &local;
  if (std::string e = CheckOptions(options); !e.empty()) {
    *error = "invalid camera options: " + e;
    return nullptr;
  }
  auto impl = std::make_unique<Impl>(options);
  impl->device_id = device_id;
  if (device_id.empty()) {
    // Remember which camera "first found" was, so a loss re-opens that one.
    arv_update_device_list();
    if (arv_get_n_devices() == 0) {
      *error = "no camera found";
      return nullptr;
    }
    impl->device_id = Str(arv_get_device_id(0));
  }
  GError* err = nullptr;
  impl->camera = arv_camera_new(impl->device_id.c_str(), &err);
  if (impl->camera == nullptr) {
    *error = Take(&err, "cannot open camera '" + impl->device_id + "'");
    if (error->empty()) *error = "cannot open camera '" + impl->device_id + "'";
    return nullptr;
  }
  if (std::string e = impl->Connect(); !e.empty()) {
    impl->Release(/*device_gone=*/false);
    *error = "camera '" + impl->device_id + "': " + e;
    return nullptr;
  }
  impl->connected = true;
  error->clear();
  return std::unique_ptr<AravisCamera>(new AravisCamera(std::move(impl)));
}

std::unique_ptr<AravisCamera> AravisCamera::Adopt(ArvCamera* camera,
                                                  const AravisCameraOptions& options,
                                                  std::string* error) {
  std::string local;
  if (error == nullptr) error = &local;
  if (camera == nullptr || !ARV_IS_CAMERA(camera)) {
    *error = "no camera to adopt";
    return nullptr;
  }
  if (std::string e = CheckOptions(options); !e.empty()) {
    *error = "invalid camera options: " + e;
    return nullptr;
  }
  auto impl = std::make_unique<Impl>(options);
  impl->adopted = true;
  impl->camera = ARV_CAMERA(g_object_ref(camera));
  GError* err = nullptr;
  impl->device_id = Str(arv_camera_get_device_id(camera, &err));
  g_clear_error(&err);
  if (std::string e = impl->Connect(); !e.empty()) {
    impl->Release(/*device_gone=*/false);
    g_object_unref(impl->camera);
    *error = "camera '" + impl->device_id + "': " + e;
    return nullptr;
  }
  impl->connected = true;
  error->clear();
  return std::unique_ptr<AravisCamera>(new AravisCamera(std::move(impl)));
}

std::string AravisCamera::Apply(const CameraSettings& requested) {
  Impl& s = *impl_;
  if (std::string e = CheckSettings(requested); !e.empty()) {
    ++s.stats.settings_refused;
    s.stats.last_error = "settings refused: " + e;
    return e;
  }
  if (!s.connected) {
    ++s.stats.settings_refused;
    const std::string e = "the camera is not connected (" + s.lost_reason + ")";
    s.stats.last_error = "settings refused: " + e;
    return e;
  }
  if (s.control_lost) {
    ++s.stats.settings_refused;
    s.MarkLost("it stopped answering (GigE Vision control lost)");
    return "camera lost: " + s.lost_reason;
  }
  const CameraSettings target = OnBinningGrid(requested);
  bool gone = false;
  std::string e = s.Write(target, s.settings, &gone);
  if (e.empty()) {
    s.settings = target;
    ++s.stats.settings_applied;
    return "";
  }
  ++s.stats.settings_refused;
  if (gone) {
    s.MarkLost(e);
    return "camera lost: " + e;
  }
  // The registers are half written: put the settings in force back, so frames keep coming.
  if (s.settings) {
    const std::string back = s.Write(*s.settings, std::nullopt, &gone);
    if (!back.empty()) {
      e += "; restoring the previous settings failed too: " + back;
      s.settings.reset();
      if (gone) s.MarkLost(back);
    }
  }
  s.stats.last_error = "settings refused: " + e;
  return e;
}

std::optional<CameraSettings> AravisCamera::settings() const { return impl_->settings; }

std::optional<CameraFrame> AravisCamera::Grab(double timeout_s, std::string* error) {
  Impl& s = *impl_;
  std::string local;
  if (error == nullptr) error = &local;
  error->clear();
  if (!(std::isfinite(timeout_s) && timeout_s >= 0)) {
    *error = "timeout " + Num(timeout_s) + " s is not a number ≥ 0";
    return std::nullopt;
  }
  const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(timeout_s));
  if (!s.connected && !s.Reconnect(deadline, error)) return std::nullopt;
  if (!s.settings) {
    *error = "no settings in force: Apply some first";
    return std::nullopt;
  }
  if (s.control_lost) {
    s.MarkLost("it stopped answering (GigE Vision control lost)");
    *error = "camera lost: " + s.lost_reason;
    return std::nullopt;
  }
  // On the camera's clock when it has one (the twin's sim time stands still while the twin waits
  // for this driver), with a wall-clock backstop; else on the wall clock.
  const std::optional<Time> camera_deadline =
      s.options.camera_now ? std::optional<Time>(s.options.camera_now() + Seconds(timeout_s))
                           : std::nullopt;
  const Clock::time_point wall_deadline =
      camera_deadline ? deadline + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(s.options.grab_backstop_s))
                      : deadline;
  uint64_t dropped = 0;
  while (!s.control_lost) {
    ArvBuffer* b = arv_stream_try_pop_buffer(s.stream);
    if (b == nullptr) {
      if (s.options.on_wait_for_frame) s.options.on_wait_for_frame(s.frames_taken);
      if (camera_deadline && s.options.camera_now() >= *camera_deadline) break;
      const auto left =
          std::chrono::duration_cast<std::chrono::microseconds>(wall_deadline - Clock::now());
      if (left.count() <= 0) break;
      // In slices, to see the camera's clock pass the deadline.
      const auto slice = camera_deadline ? std::min<std::chrono::microseconds>(
                                               left, std::chrono::microseconds(20000))
                                         : left;
      b = arv_stream_timeout_pop_buffer(s.stream, static_cast<guint64>(slice.count()));
      if (b == nullptr) continue;
    }
    s.CountTaken(b);
    std::optional<CameraFrame> frame = s.Read(b);
    s.Recycle(b);
    if (frame) {
      ++s.stats.frames_delivered;
      s.consecutive_timeouts = 0;
      return frame;
    }
    ++dropped;
  }
  ++s.stats.timeouts;
  ++s.consecutive_timeouts;
  std::string lost;
  if (s.control_lost) {
    lost = "it stopped answering (GigE Vision control lost)";
  } else if (s.consecutive_timeouts >= s.options.lost_after_timeouts) {
    lost = "no frame in " + std::to_string(s.consecutive_timeouts) + " grabs in a row";
  }
  if (!lost.empty()) {
    s.MarkLost(lost);
    *error = "camera lost: " + lost;
    return std::nullopt;
  }
  *error = "no frame within " + Num(timeout_s) + " s";
  if (dropped > 0) *error += " (" + std::to_string(dropped) + " stale frames dropped)";
  s.stats.last_error = *error;
  return std::nullopt;
}

CameraDeviceStats AravisCamera::stats() const { return impl_->stats; }

CameraInfo AravisCamera::info() const { return impl_->info; }

bool AravisCamera::connected() const { return impl_->connected; }

std::vector<DeviceEvent> AravisCamera::TakeEvents() {
  std::vector<DeviceEvent> out;
  out.swap(impl_->events);
  return out;
}

}  // namespace kestrel::agent::camera
