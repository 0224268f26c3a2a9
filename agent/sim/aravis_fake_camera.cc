#include "agent/sim/aravis_fake_camera.h"

#include <arv.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <vector>

namespace kestrel::agent::sim {

namespace {

constexpr size_t kRingSize = 2048;  // ≥ 2 s of states at 1 kHz: covers the longest exposure
// Wall-clock time without sim progress after which a waiting fill gives up with a black frame.
constexpr auto kStallWall = std::chrono::seconds(10);

bool FormatFromArv(ArvPixelFormat f, CameraPixelFormat* out) {
  switch (f) {
    case ARV_PIXEL_FORMAT_MONO_8:
      *out = CameraPixelFormat::kMono8;
      return true;
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
      *out = CameraPixelFormat::kBayerRG8;
      return true;
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
      *out = CameraPixelFormat::kBayerGR8;
      return true;
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
      *out = CameraPixelFormat::kBayerGB8;
      return true;
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      *out = CameraPixelFormat::kBayerBG8;
      return true;
    case ARV_PIXEL_FORMAT_RGB_8_PACKED:
      *out = CameraPixelFormat::kRgb8;
      return true;
    default:
      return false;
  }
}

guint32 Register(ArvFakeCamera* fake, guint32 address) {
  guint32 v = 0;
  arv_fake_camera_read_register(fake, address, &v);
  return v;
}

// Replaces `from` by `to` inside the first block that starts with `start` and ends with `end`.
bool ReplaceInBlock(std::string* xml, const std::string& start, const std::string& end,
                    const std::string& from, const std::string& to) {
  const size_t b = xml->find(start);
  if (b == std::string::npos) return false;
  const size_t e = xml->find(end, b);
  if (e == std::string::npos) return false;
  const size_t f = xml->find(from, b);
  if (f == std::string::npos || f > e) return false;
  xml->replace(f, from.size(), to);
  return true;
}

// Replaces the whole block from `start` to the end of `end`.
bool ReplaceBlock(std::string* xml, const std::string& start, const std::string& end,
                  const std::string& to) {
  const size_t b = xml->find(start);
  if (b == std::string::npos) return false;
  const size_t e = xml->find(end, b);
  if (e == std::string::npos) return false;
  xml->replace(b, e + end.size() - b, to);
  return true;
}

std::string BinningEnumeration(const std::string& axis) {
  std::string s = "<Enumeration Name=\"Binning" + axis + "\" NameSpace=\"Standard\">\n";
  s += "\t\t<Description>Binning in " +
       std::string(axis == "Horizontal" ? "horizontal" : "vertical") +
       " direction: 1, 2 or 4.</Description>\n";
  for (int b : {1, 2, 4}) {
    s += "\t\t<EnumEntry Name=\"X" + std::to_string(b) + "\" NameSpace=\"Custom\"><Value>" +
         std::to_string(b) + "</Value></EnumEntry>\n";
  }
  s += "\t\t<pValue>Binning" + axis + "Register</pValue>\n\t</Enumeration>";
  return s;
}

std::string SwissKnife(const std::string& name, const std::string& ns,
                       const std::vector<std::pair<std::string, std::string>>& vars,
                       const std::string& formula) {
  std::string s = "\t<IntSwissKnife Name=\"" + name + "\" NameSpace=\"" + ns + "\">\n";
  for (const auto& [var, node] : vars)
    s += "\t\t<pVariable Name=\"" + var + "\">" + node + "</pVariable>\n";
  s += "\t\t<Formula>" + formula + "</Formula>\n\t</IntSwissKnife>\n\n";
  return s;
}

// The fake's GenICam description made to behave like the UI-1490SE (see the header).
std::string PatchGenicam(std::string xml, const CameraOptions& o, std::string* error) {
  bool ok = true;
  auto need = [&](bool done, const char* what) {
    if (!done && error->empty())
      *error = std::string("cannot patch the fake's GenICam XML: ") + what + " not found";
    ok = ok && done;
  };
  need(ReplaceBlock(&xml, "<Integer Name=\"BinningHorizontal\"", "</Integer>",
                    BinningEnumeration("Horizontal")),
       "BinningHorizontal");
  need(ReplaceBlock(&xml, "<Integer Name=\"BinningVertical\"", "</Integer>",
                    BinningEnumeration("Vertical")),
       "BinningVertical");
  need(ReplaceInBlock(&xml, "<Integer Name=\"Width\"", "</Integer>", "<pMax>SensorWidth</pMax>",
                      "<pMax>KestrelWidthLimit</pMax>"),
       "Width's maximum");
  need(ReplaceInBlock(&xml, "<Integer Name=\"Height\"", "</Integer>", "<pMax>SensorHeight</pMax>",
                      "<pMax>KestrelHeightLimit</pMax>"),
       "Height's maximum");
  need(ReplaceInBlock(&xml, "<Integer Name=\"OffsetX\"", "</Integer>", "<pMax>SensorWidth</pMax>",
                      "<pMax>KestrelOffsetXLimit</pMax>"),
       "OffsetX's maximum");
  need(ReplaceInBlock(&xml, "<Integer Name=\"OffsetY\"", "</Integer>", "<pMax>SensorHeight</pMax>",
                      "<pMax>KestrelOffsetYLimit</pMax>"),
       "OffsetY's maximum");
  for (const char* entry : {"BayerBG8", "BayerGB8", "BayerGR8", "Mono16"}) {
    need(ReplaceBlock(&xml, std::string("<EnumEntry Name=\"") + entry + "\"", "</EnumEntry>", ""),
         entry);
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "<Min>%.1f</Min>", o.exposure_min_us);
  need(ReplaceInBlock(&xml, "<Float Name=\"ExposureTimeAbs\"", "</Float>", "<Min>10.0</Min>", buf),
       "ExposureTimeAbs's minimum");
  std::snprintf(buf, sizeof buf, "<Max>%.1f</Max>", o.exposure_max_us);
  need(ReplaceInBlock(&xml, "<Float Name=\"ExposureTimeAbs\"", "</Float>", "<Max>10000000.0</Max>",
                      buf),
       "ExposureTimeAbs's maximum");
  std::snprintf(buf, sizeof buf, "<Max>%d</Max>", static_cast<int>(std::floor(o.gain_max_db)));
  need(ReplaceInBlock(&xml, "<Integer Name=\"GainRaw\"", "</Integer>", "<Max>10</Max>", buf),
       "GainRaw's maximum");
  std::string nodes;
  nodes += SwissKnife("WidthMax", "Standard", {{"SW", "SensorWidth"}, {"BH", "BinningHorizontal"}},
                      "SW / BH");
  nodes += SwissKnife("HeightMax", "Standard", {{"SH", "SensorHeight"}, {"BV", "BinningVertical"}},
                      "SH / BV");
  nodes +=
      SwissKnife("KestrelWidthLimit", "Custom", {{"WM", "WidthMax"}, {"OX", "OffsetX"}}, "WM - OX");
  nodes += SwissKnife("KestrelHeightLimit", "Custom", {{"HM", "HeightMax"}, {"OY", "OffsetY"}},
                      "HM - OY");
  nodes +=
      SwissKnife("KestrelOffsetXLimit", "Custom", {{"WM", "WidthMax"}, {"W", "Width"}}, "WM - W");
  nodes +=
      SwissKnife("KestrelOffsetYLimit", "Custom", {{"HM", "HeightMax"}, {"H", "Height"}}, "HM - H");
  const size_t end = xml.rfind("</RegisterDescription>");
  need(end != std::string::npos, "</RegisterDescription>");
  if (ok) xml.insert(end, nodes);
  return ok ? xml : std::string();
}

}  // namespace

struct AravisFakeCamera::Impl {
  Impl(const CameraOptions& o, const RayCaster* world, uint64_t seed)
      : options(o), seed(seed), sim(o, world, seed), mount(o) {}

  const CameraOptions options;
  const uint64_t seed;
  CameraSim sim;       // the fake's thread only
  PanTiltMount mount;  // the twin's thread only
  std::atomic<bool> tilt_commanded{false};
  std::atomic<double> commanded_tilt_rad{0};
  std::atomic<double> tilt_rad{0};

  ArvCamera* camera = nullptr;
  ArvFakeCamera* fake = nullptr;
  bool fill_installed = false;

  // Shared between the twin's thread and the fake's.
  mutable std::mutex mu;
  std::condition_variable published;
  std::vector<CameraMountState> ring = std::vector<CameraMountState>(kRingSize);
  size_t ring_next = 0, ring_count = 0;
  bool closed = false;
  std::string last_error;
  AravisFakeCameraStats stats;
  uint64_t frames_served = 0;  // buffers filled, rendered or black
  // A fill waiting for sim time to pass due, the exposure end of a frame with these settings.
  bool waiting = false;
  Time waiting_due{};
  CameraFrameRequest waiting_request;

  // The fake's thread only.
  CameraFrameRequest served;  // settings of the last frame served (or the power-on settings)
  bool switch_pending = false;
  Time switch_start{};
  const Duration period = Seconds(1.0 / options.frame_rate_hz);
  bool has_served_end = false;
  Time served_end{};  // exposure end of the last frame rendered

  static void Fill(ArvBuffer* buffer, void* data, guint32 exposure_us, guint32 gain,
                   ArvPixelFormat format) {
    Impl* s = static_cast<Impl*>(data);
    s->Serve(buffer, exposure_us, gain, format);
    std::lock_guard<std::mutex> lock(s->mu);
    ++s->frames_served;
  }

  // The settings as the registers hold them now.
  CameraFrameRequest RegisterRequest(bool* format_known) const {
    CameraFrameRequest r;
    const int bh = static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_HORIZONTAL));
    const int bv = static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_VERTICAL));
    r.readout = {static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_X_OFFSET)) * bh,
                 static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_Y_OFFSET)) * bv,
                 static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH)) * bh,
                 static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT)) * bv,
                 bh,
                 bv};
    *format_known = FormatFromArv(Register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT), &r.format);
    r.exposure_us = Register(fake, ARV_FAKE_CAMERA_REGISTER_EXPOSURE_TIME_US);
    r.gain_db = Register(fake, ARV_FAKE_CAMERA_REGISTER_GAIN_RAW);
    return r;
  }

  // The state at time t from the ring, interpolated between neighbours; mu held, ring not empty.
  CameraMountState StateAt(Time t) const {
    const size_t oldest = (ring_next + kRingSize - ring_count) % kRingSize;
    auto at = [&](size_t k) -> const CameraMountState& { return ring[(oldest + k) % kRingSize]; };
    if (t <= at(0).body.time) return at(0);
    if (t >= at(ring_count - 1).body.time) return at(ring_count - 1);
    size_t lo = 0, hi = ring_count - 1;  // at(lo).time < t <= at(hi).time
    while (hi - lo > 1) {
      const size_t mid = (lo + hi) / 2;
      (at(mid).body.time < t ? lo : hi) = mid;
    }
    const CameraMountState& a = at(lo);
    const CameraMountState& b = at(hi);
    const double f =
        ToSeconds(t - a.body.time) / std::max(1e-12, ToSeconds(b.body.time - a.body.time));
    CameraMountState s = a;
    s.body.time = t;
    s.body.position_world = (1 - f) * a.body.position_world + f * b.body.position_world;
    s.body.velocity_world = (1 - f) * a.body.velocity_world + f * b.body.velocity_world;
    s.body.world_R_body = a.body.world_R_body.slerp(f, b.body.world_R_body);
    s.tilt_rad = (1 - f) * a.tilt_rad + f * b.tilt_rad;
    return s;
  }

  Time Latest() const { return ring[(ring_next + kRingSize - 1) % kRingSize].body.time; }

  void Blank(ArvBuffer* buffer, uint8_t* out, size_t bytes, Time stamp, const std::string& why) {
    if (out != nullptr) std::memset(out, 0, bytes);
    arv_buffer_set_timestamp(buffer, static_cast<guint64>(std::max<int64_t>(0, stamp.count())));
    std::lock_guard<std::mutex> lock(mu);
    ++stats.frames_blank;
    if (!why.empty()) last_error = why;
  }

  void Serve(ArvBuffer* buffer, guint32 exposure_us, guint32 gain, ArvPixelFormat arg_format) {
    gint x = 0, y = 0, w = 0, h = 0;
    arv_buffer_get_image_region(buffer, &x, &y, &w, &h);
    // The buffer's format was read with its region; the payload check used the same registers.
    const ArvPixelFormat buffer_format = arv_buffer_get_image_pixel_format(buffer);
    const size_t bytes = static_cast<size_t>(std::max(0, w)) * static_cast<size_t>(std::max(0, h)) *
                         (ARV_PIXEL_FORMAT_BIT_PER_PIXEL(buffer_format) / 8);
    uint8_t* out = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
    Time now{};
    bool was_closed = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      was_closed = closed;
      if (ring_count > 0) now = Latest();
    }
    if (was_closed) {
      if (out != nullptr) std::memset(out, 0, bytes);
      return;
    }
    CameraFrameRequest request;
    const int bh = static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_HORIZONTAL));
    const int bv = static_cast<int>(Register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_VERTICAL));
    request.readout = {x * bh, y * bv, w * bh, h * bv, bh, bv};
    const bool known = FormatFromArv(buffer_format, &request.format) && buffer_format == arg_format;
    request.exposure_us = exposure_us;
    request.gain_db = gain;
    if (!known) {
      Blank(buffer, out, bytes, now,
            std::string("pixel format 0x") + std::to_string(buffer_format) +
                " is not one the camera offers (Mono8, BayerRG8, RGB8)");
      return;
    }
    if (std::string e = sim.CheckRequest(request); !e.empty()) {
      Blank(buffer, out, bytes, now, "the camera rejects these settings: " + e);
      return;
    }

    std::unique_lock<std::mutex> lock(mu);
    if (ring_count == 0) {
      lock.unlock();
      Blank(buffer, out, bytes, now, "no body state published yet");
      return;
    }
    const Duration exposure = Seconds(request.exposure_us * 1e-6);
    // The free-running camera ends an exposure at every multiple of the frame period of sim time
    // (a fixed grid: which frames exist does not depend on when the fake's thread got here); a
    // new profile first needs its switch time, then one exposure.
    Time due = has_served_end ? std::max(served_end + period, Latest()) : Latest();
    const double switch_s = SwitchTimeS(options, served, request);
    if (switch_s > 0) {
      if (!switch_pending) {
        switch_pending = true;
        switch_start = Latest();
        ++stats.switches;
      }
      due = std::max(due, switch_start + Seconds(switch_s) + exposure);
    }
    due = OnFrameGrid(due);
    waiting = true;
    waiting_due = due;
    waiting_request = request;
    bool stale = false;
    // A driver that stops the acquisition (to drop the stream, whose destruction joins this
    // thread) or a twin that stops advancing must not hold this thread forever.
    const bool was_acquiring = arv_fake_camera_get_acquisition_status(fake) != 0;
    Time seen = Latest();
    auto stalled_at = std::chrono::steady_clock::now() + kStallWall;
    while (!closed && Latest() < due) {
      published.wait_for(lock, std::chrono::milliseconds(5));
      if (StaleLocked(request) ||
          (was_acquiring && arv_fake_camera_get_acquisition_status(fake) == 0)) {
        // The driver is writing settings or stopped acquiring: this frame never gets exposed.
        stale = true;
        break;
      }
      if (Latest() != seen) {
        seen = Latest();
        stalled_at = std::chrono::steady_clock::now() + kStallWall;
      } else if (std::chrono::steady_clock::now() >= stalled_at) {
        ++stats.stalled;
        last_error = "the twin stopped advancing: a black frame served";
        stale = true;
        break;
      }
    }
    waiting = false;
    // A frame already due at entry skipped the loop: its settings may have changed since the fake
    // read them.
    if (!stale && StaleLocked(request)) stale = true;
    if (closed) {
      lock.unlock();
      Blank(buffer, out, bytes, Time{}, "");
      return;
    }
    if (stale) {
      // Never exposed: stamped at time zero, before any change the driver makes, so that its
      // "exposed before the change" rule drops it whatever the settings it carries.
      lock.unlock();
      Blank(buffer, out, bytes, Time{}, "");
      return;
    }
    switch_pending = false;
    served = request;
    served_end = due;
    has_served_end = true;
    const CameraMountState a = StateAt(due - exposure);
    const CameraMountState b = StateAt(due);
    lock.unlock();
    Render(buffer, request, a, b, out, bytes, due - exposure);
  }

  // The first frame time at or after t.
  Time OnFrameGrid(Time t) const {
    const int64_t p = period.count();
    return Time(std::max<int64_t>(0, (t.count() + p - 1) / p) * p);
  }

  // Whether the registers no longer hold the settings of the frame being filled (mu held).
  bool StaleLocked(const CameraFrameRequest& request) const {
    bool known = true;
    return SwitchTimeS(options, RegisterRequest(&known), request) > 0 || !known;
  }

  void Render(ArvBuffer* buffer, const CameraFrameRequest& request, const CameraMountState& a,
              const CameraMountState& b, uint8_t* out, size_t bytes, Time stamp) {
    // The frame's noise from the seed and its exposure time alone (splitmix64 of both).
    uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(stamp.count());
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    sim.SetNoiseSeed(z ^ (z >> 31));
    const auto t0 = std::chrono::steady_clock::now();
    const std::string e = sim.Render(request, a, b, out, bytes);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!e.empty()) {
      Blank(buffer, out, bytes, stamp, "cannot render: " + e);
      return;
    }
    arv_buffer_set_timestamp(buffer, static_cast<guint64>(std::max<int64_t>(0, stamp.count())));
    std::lock_guard<std::mutex> lock(mu);
    ++stats.frames_rendered;
    stats.last_render_ms = ms;
  }
};

AravisFakeCamera::AravisFakeCamera(const CameraOptions& options, const RayCaster* world,
                                   uint64_t seed)
    : impl_(std::make_unique<Impl>(options, world, seed)) {
  impl_->tilt_rad = impl_->mount.tilt_rad();
}

AravisFakeCamera::~AravisFakeCamera() {
  Close();
  if (impl_->camera != nullptr) g_object_unref(impl_->camera);
}

std::string AravisFakeCamera::Open(const std::string& device_id) {
  Impl& s = *impl_;
  if (s.camera != nullptr) return "the camera is already open";
  arv_enable_interface("Fake");

  // The fake's own GenICam description, patched, handed to the fake through a temporary file.
  ArvFakeCamera* probe = arv_fake_camera_new("kestrel-xml");
  if (probe == nullptr) return "cannot create an Aravis fake camera";
  size_t size = 0;
  const char* xml = arv_fake_camera_get_genicam_xml(probe, &size);
  std::string error;
  const std::string patched =
      xml ? PatchGenicam(std::string(xml, size), s.options, &error) : std::string();
  g_object_unref(probe);
  if (patched.empty()) return error.empty() ? "the fake camera has no GenICam description" : error;
  char path[] = "/tmp/kestrel_fake_camera_XXXXXX.xml";
  const int fd = mkstemps(path, 4);
  if (fd < 0) return "cannot write the fake camera's GenICam description to /tmp";
  const bool written =
      write(fd, patched.data(), patched.size()) == static_cast<ssize_t>(patched.size());
  close(fd);
  if (!written) {
    unlink(path);
    return "cannot write the fake camera's GenICam description to /tmp";
  }
  GError* err = nullptr;
  arv_set_fake_camera_genicam_filename(path);
  s.camera = arv_camera_new(device_id.c_str(), &err);
  arv_set_fake_camera_genicam_filename(
      nullptr);  // the file is read at creation; leave other fakes alone
  unlink(path);
  if (s.camera == nullptr) {
    std::string m = "cannot open the Aravis fake camera '" + device_id + "'" +
                    (err ? ": " + std::string(err->message) : "");
    g_clear_error(&err);
    return m;
  }
  ArvDevice* device = arv_camera_get_device(s.camera);
  if (!ARV_IS_FAKE_DEVICE(device)) {
    g_object_unref(s.camera);
    s.camera = nullptr;
    return "'" + device_id + "' is not an in-process fake camera (use Fake_1)";
  }
  s.fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(device));
  // The sensor's size: read-only to the driver, plain memory in the simulator.
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH,
                                 s.options.sensor_width_px);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT,
                                 s.options.sensor_height_px);
  // The fake's stream thread sleeps a frame period of wall-clock time between fills; at 1 kHz it
  // never holds the frames back, which the fill paces in sim time instead.
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 1000);
  bool known = true;
  s.served = s.RegisterRequest(&known);  // the power-on settings need no switch
  arv_fake_camera_set_fill_pattern(s.fake, &Impl::Fill, &s);
  s.fill_installed = true;
  return "";
}

ArvCamera* AravisFakeCamera::camera() const { return impl_->camera; }

void AravisFakeCamera::Update(const BodyState& truth) {
  Impl& s = *impl_;
  if (s.tilt_commanded.exchange(false)) s.mount.CommandTilt(s.commanded_tilt_rad.load());
  s.mount.Update(truth.time);
  s.tilt_rad = s.mount.tilt_rad();
  {
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.ring_count > 0 && truth.time < s.Latest()) s.ring_count = 0;  // time went back: a new run
    s.ring[s.ring_next] = CameraMountState{truth, s.mount.tilt_rad()};
    s.ring_next = (s.ring_next + 1) % kRingSize;
    s.ring_count = std::min(kRingSize, s.ring_count + 1);
  }
  s.published.notify_all();
}

bool AravisFakeCamera::CommandTilt(double tilt_rad) {
  if (!std::isfinite(tilt_rad)) return false;
  impl_->commanded_tilt_rad = tilt_rad;
  impl_->tilt_commanded = true;
  return true;
}

double AravisFakeCamera::tilt_rad() const { return impl_->tilt_rad; }

std::string AravisFakeCamera::last_error() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->last_error;
}

AravisFakeCameraStats AravisFakeCamera::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->stats;
}

const CameraOptions& AravisFakeCamera::options() const { return impl_->options; }

void AravisFakeCamera::Close() {
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    s.closed = true;
  }
  s.published.notify_all();
  if (s.fill_installed) {
    // Takes the fake's fill mutex: returns once a fill in progress has finished.
    arv_fake_camera_set_fill_pattern(s.fake, nullptr, nullptr);
    s.fill_installed = false;
  }
}

bool AravisFakeCamera::IdleBeyond(Time now, uint64_t* frames_served) const {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  *frames_served = s.frames_served;
  return s.closed || (s.waiting && s.waiting_due > now && !s.StaleLocked(s.waiting_request));
}

}  // namespace kestrel::agent::sim
