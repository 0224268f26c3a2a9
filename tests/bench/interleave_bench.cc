// kestrel-interleave-bench: the paper's Figure 7 for Kestrel's pipeline
// (single-camera-interleaved-inspection.md, sections 4.2 and 4.3): detail frames per second, and
// overviews per second and Mbit/s, against 1..16 interleaved overviews, and the adaptive choice at
// one detail a second within 20 Mbit/s. Prints JSON.
//
// The scheduler (InterleaveScheduler) runs unchanged against a simulated camera timeline in sim
// time: the twin's camera profile switches (0.17 s to detail, 0.19 s to overview), then frames at
// the model interval of their settings; one processing worker turns each frame into its image and
// JPEG (frame_processing and cv::imencode), taking the time those really took on this machine
// (times --cpu-scale) for frames the twin's CameraSim rendered in the shipped boiler.
//
// Flags (--name=value): --sim-s (60) --warmup-s (5) --overview-quality (80) --detail-quality (90)
// --aoi-width (600) --aoi-height (480) --cpu-scale (1) --readout-bytes-per-s (the paper's full
// frames at 2 fps) --frame-overhead-s (0) --repeats (10) --world (the shipped boiler) --dump-dir
// (none: where to write the encoded frames for a look).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <iostream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/camera/frame_processing.h"
#include "agent/camera/interleave_scheduler.h"
#include "agent/sim/camera_sim.h"
#include "agent/sim/world.h"

namespace kestrel::agent::camera {
namespace {

using json = nlohmann::ordered_json;

struct Flags {
  double sim_s = 60;
  double warmup_s = 5;
  int overview_quality = 80;
  int detail_quality = 90;
  int aoi_width_px = 600;  // the paper's detail (sections 4.1, 4.2)
  int aoi_height_px = 480;
  double cpu_scale = 1;
  // The paper's full frames reached the board at 2 fps (section 4.1): 3840 × 2748 bytes in 0.5 s.
  double readout_bytes_per_s = 3840.0 * 2748.0 * 2.0;
  double frame_overhead_s = 0;
  int repeats = 10;
  std::string world = std::string(KESTREL_SOURCE_DIR_DEFAULT) + "/resources/worlds/boiler.yaml";
  std::string dump_dir;  // non-empty: the encoded frames are written there for a look
};

bool ParseFlags(int argc, char** argv, Flags* f, std::string* error) {
  const std::map<std::string, double*> doubles = {
      {"--sim-s", &f->sim_s},
      {"--warmup-s", &f->warmup_s},
      {"--cpu-scale", &f->cpu_scale},
      {"--readout-bytes-per-s", &f->readout_bytes_per_s},
      {"--frame-overhead-s", &f->frame_overhead_s}};
  const std::map<std::string, int*> ints = {{"--overview-quality", &f->overview_quality},
                                            {"--detail-quality", &f->detail_quality},
                                            {"--aoi-width", &f->aoi_width_px},
                                            {"--aoi-height", &f->aoi_height_px},
                                            {"--repeats", &f->repeats}};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq),
                      value = eq == std::string::npos ? "" : arg.substr(eq + 1);
    char* end = nullptr;
    if (name == "--world" && !value.empty()) {
      f->world = value;
    } else if (name == "--dump-dir" && !value.empty()) {
      f->dump_dir = value;
    } else if (auto d = doubles.find(name); d != doubles.end() && !value.empty()) {
      *d->second = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !std::isfinite(*d->second) || *d->second < 0) {
        *error = name + ": '" + value + "' is not a number of 0 or more";
        return false;
      }
    } else if (auto n = ints.find(name); n != ints.end() && !value.empty()) {
      *n->second = static_cast<int>(std::strtol(value.c_str(), &end, 10));
      if (*end != '\0' || *n->second <= 0) {
        *error = name + ": '" + value + "' is not a positive integer";
        return false;
      }
    } else {
      *error = "unknown or valueless flag '" + arg +
               "' (see the comment at the top of interleave_bench.cc)";
      return false;
    }
  }
  if (f->warmup_s >= f->sim_s) {
    *error = "--warmup-s must be shorter than --sim-s";
    return false;
  }
  if (!(f->readout_bytes_per_s > 0)) {
    *error = "--readout-bytes-per-s must be positive";
    return false;
  }
  return true;
}

// The camera timeline's model: a frame follows the previous one after its exposure or its
// readout, whichever is longer (exposure and readout overlap when free-running), plus overhead.
struct CameraModel {
  double readout_bytes_per_s;
  double frame_overhead_s;
  double to_detail_s;
  double to_overview_s;
  double overview_interval_override_s = 0;  // > 0: overviews this far apart instead

  double IntervalS(const CameraSettings& s) const {
    if (s.format == PixelFormat::kMono8 && overview_interval_override_s > 0)
      return overview_interval_override_s;
    const double bytes = static_cast<double>(s.readout.readout_width_px()) *
                         s.readout.readout_height_px() * BytesPerPixel(s.format);
    return std::max(s.exposure_us * 1e-6, bytes / readout_bytes_per_s) + frame_overhead_s;
  }
};

// What processing a frame of one mode costs and gives, measured on rendered frames.
struct ModeCost {
  double process_ms = 0;           // frame_processing, median
  double encode_ms = 0;            // JPEG (detail: RGB to BGR for OpenCV first), median
  std::vector<size_t> jpeg_bytes;  // one per rendered frame
  double mean_level = 0;           // mean raw level of the rendered frames, 0..255
  int width = 0, height = 0;
  double total_s(double scale) const { return scale * (process_ms + encode_ms) * 1e-3; }
  double mean_bytes() const {
    double sum = 0;
    for (size_t b : jpeg_bytes) sum += static_cast<double>(b);
    return jpeg_bytes.empty() ? 0 : sum / jpeg_bytes.size();
  }
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

sim::CameraFrameRequest RequestOf(const CameraSettings& s) {
  sim::CameraFrameRequest r;
  r.readout = s.readout;
  r.format = s.format == PixelFormat::kBayerRG8 ? sim::CameraPixelFormat::kBayerRG8
                                                : sim::CameraPixelFormat::kMono8;
  r.exposure_us = s.exposure_us;
  r.gain_db = s.gain_db;
  return r;
}

// Renders frames with settings at a few hovering poses 1.5 m from the boiler's south wall (its
// corrosion patch, target 1), then times processing and encoding each of them repeats times.
std::string MeasureMode(sim::CameraSim* cam, const CameraSettings& settings, const Flags& flags,
                        ModeCost* out) {
  const bool detail = settings.format == PixelFormat::kBayerRG8;
  const int quality = detail ? flags.detail_quality : flags.overview_quality;
  const sim::CameraFrameRequest request = RequestOf(settings);
  std::vector<double> process_ms, encode_ms;
  double level_sum = 0;
  const double offsets_m[][2] = {{-0.10, 0.0}, {-0.03, 0.05}, {0.04, -0.04}, {0.11, 0.02}};
  uint64_t id = 0;
  for (const auto& offset : offsets_m) {
    sim::CameraMountState s;
    s.body.position_world = Eigen::Vector3d(
        2.0 + offset[0], 1.5 + 0.03 + cam->options().mount_offset_body_m.x(), 6.0 + offset[1]);
    s.body.yaw_rad = -M_PI / 2;
    s.body.world_R_body = sim::RotationFromEuler(0, 0, s.body.yaw_rad);
    sim::CameraMountState end = s;
    end.body.time = Seconds(settings.exposure_us * 1e-6);
    CameraFrame frame;
    frame.frame_id = ++id;
    frame.settings = settings;
    frame.raw.width = settings.readout.readout_width_px();
    frame.raw.height = settings.readout.readout_height_px();
    frame.raw.channels = 1;
    frame.raw.data.resize(request.bytes());
    if (std::string e = cam->Render(request, s, end, frame.raw.data.data(), frame.raw.data.size());
        !e.empty())
      return "rendering: " + e;
    double sum = 0;
    for (uint8_t v : frame.raw.data) sum += v;
    level_sum += sum / frame.raw.data.size();

    Image image;
    cv::Mat bgr;
    std::vector<uint8_t> jpeg;
    const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality};
    for (int r = 0; r <= flags.repeats; ++r) {  // r = 0 warms the caches and is not counted
      const auto t0 = std::chrono::steady_clock::now();
      const std::string e =
          detail ? MakeDetailImage(frame, &image) : MakeOverviewImage(frame, &image);
      if (!e.empty()) return e;
      const auto t1 = std::chrono::steady_clock::now();
      cv::Mat mat(image.height, image.width, CV_8UC(image.channels), image.data.data());
      if (detail) {
        cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);  // OpenCV's encoders take BGR
        cv::imencode(".jpg", bgr, jpeg, params);
      } else {
        cv::imencode(".jpg", mat, jpeg, params);
      }
      const auto t2 = std::chrono::steady_clock::now();
      if (r == 0) continue;
      process_ms.push_back(Ms(t1 - t0));
      encode_ms.push_back(Ms(t2 - t1));
    }
    out->jpeg_bytes.push_back(jpeg.size());
    out->width = image.width;
    out->height = image.height;
    if (!flags.dump_dir.empty()) {
      // PNG of what was encoded, for a look at the frames the sizes come from.
      const std::string path =
          flags.dump_dir + "/" + (detail ? "detail_" : "overview_") + std::to_string(id) + ".png";
      const cv::Mat mat(image.height, image.width, CV_8UC(image.channels), image.data.data());
      if (!cv::imwrite(path, detail ? bgr : mat)) return "cannot write " + path;
    }
  }
  out->process_ms = Median(process_ms);
  out->encode_ms = Median(encode_ms);
  out->mean_level = level_sum / std::size(offsets_m);
  return "";
}

struct RunResult {
  double detail_fps = 0;           // sent (encoded) details per second after the warm-up
  double overview_fps = 0;         // sent overviews per second
  double mbit_per_s = 0;           // encoded bits sent
  uint64_t overviews_dropped = 0;  // waiting overviews replaced by a newer one (worker busy)
  InterleaveChoice choice;
  InterleaveStats stats;
};

// Runs the scheduler for flags.sim_s of sim time against the camera model and the processing
// worker; the rates count what was encoded after the warm-up.
RunResult Run(const InterleaveOptions& options, const geometry::SensorReadout& aoi,
              const CameraModel& camera, const ModeCost& overview, const ModeCost& detail,
              const Flags& flags) {
  InterleaveScheduler scheduler(options);
  if (std::string e = scheduler.SetDetailAoi(aoi); !e.empty()) throw std::runtime_error(e);
  const Time end = Seconds(flags.sim_s), warmup = Seconds(flags.warmup_s);
  const Duration cost[2] = {Seconds(overview.total_s(flags.cpu_scale)),
                            Seconds(detail.total_s(flags.cpu_scale))};
  const ModeCost* costs[2] = {&overview, &detail};
  size_t next_size[2] = {0, 0};

  CameraSettings current;
  bool applied = false;
  Time next_frame{};
  const auto apply = [&](Time t) {
    const CameraSettings s = scheduler.NextSettings();
    if (std::string e = scheduler.OnSettingsApplied(s, t); !e.empty()) throw std::runtime_error(e);
    const bool to_detail = s.format == PixelFormat::kBayerRG8;
    const double switch_s = !applied ? 0 : to_detail ? camera.to_detail_s : camera.to_overview_s;
    current = s;
    applied = true;
    next_frame = t + Seconds(switch_s + camera.IntervalS(s));
  };
  struct Job {
    CameraSettings settings;
    int mode;
  };
  std::deque<Job> queue;
  bool busy = false;
  Job running{};
  Time done{};
  RunResult result;
  uint64_t sent[2] = {0, 0};
  double bits = 0;
  const auto start_next = [&](Time t) {
    if (queue.empty()) return;
    running = queue.front();
    queue.pop_front();
    busy = true;
    done = t + cost[running.mode];
  };

  apply(Time{});
  while (true) {
    if (busy && done <= next_frame) {
      if (done > end) break;
      const ModeCost& m = *costs[running.mode];
      const size_t bytes = m.jpeg_bytes[next_size[running.mode]++ % m.jpeg_bytes.size()];
      if (std::string e = scheduler.OnFrameEncoded(running.settings, bytes, done); !e.empty())
        throw std::runtime_error(e);
      if (done >= warmup) {
        ++sent[running.mode];
        bits += 8.0 * bytes;
      }
      busy = false;
      start_next(done);
      continue;
    }
    const Time t = next_frame;
    if (t > end) break;
    const FrameVerdict v = scheduler.OnFrameArrived(current, t);
    if (!v.error.empty()) throw std::runtime_error(v.error);
    if (v.counted) {
      const int mode = v.mode == FrameMode::kDetail ? 1 : 0;
      // The driver keeps the newest overview waiting (a stale one is no use to servoing);
      // details all wait.
      if (mode == 0 && !queue.empty() && queue.back().mode == 0) {
        queue.pop_back();
        ++result.overviews_dropped;
      }
      queue.push_back({current, mode});
      if (!busy) start_next(t);
    }
    next_frame = t + Seconds(camera.IntervalS(current));
    if (scheduler.SwitchDue()) apply(t);
  }
  const double window_s = flags.sim_s - flags.warmup_s;
  result.overview_fps = sent[0] / window_s;
  result.detail_fps = sent[1] / window_s;
  result.mbit_per_s = bits / window_s * 1e-6;
  result.choice = scheduler.Choice();
  result.stats = scheduler.Stats(end);
  return result;
}

json TimingJson(const TimingStats& t) {
  return {{"last_s", t.last_s}, {"mean_s", t.mean_s}, {"max_s", t.max_s}, {"count", t.count}};
}

double Round(double x, double digits = 3) {
  const double k = std::pow(10.0, digits);
  return std::round(x * k) / k;
}

json ChoiceJson(const InterleaveChoice& c) {
  return {{"overviews_per_detail", c.overviews_per_detail},
          {"bound_by", InterleaveBoundName(c.bound)},
          {"constraints_met", c.constraints_met},
          {"predicted_cycle_s", Round(c.predicted_cycle_s, 4)},
          {"predicted_detail_fps", Round(c.predicted_detail_rate_hz)},
          {"predicted_overview_fps", Round(c.predicted_overview_rate_hz)},
          {"predicted_mbit_per_s", Round(c.predicted_bit_rate_bit_per_s * 1e-6)}};
}

json RunJson(const RunResult& r) {
  return {{"detail_fps", Round(r.detail_fps)},
          {"overview_fps", Round(r.overview_fps)},
          {"mbit_per_s", Round(r.mbit_per_s)},
          {"overviews_dropped", r.overviews_dropped}};
}

// Figure 7: fixed N = 1..16, and the largest N meeting the detail rate within the budget.
json Figure7(const geometry::SensorReadout& aoi, const CameraModel& camera, const ModeCost& ov,
             const ModeCost& de, const Flags& flags, double rate_hz, double budget_bit_per_s,
             int* largest_n, RunResult* at_largest) {
  json rows = json::array();
  *largest_n = 0;
  for (int n = 1; n <= kMaxOverviewsPerDetail; ++n) {
    InterleaveOptions o;
    o.overviews_per_detail = n;
    const RunResult r = Run(o, aoi, camera, ov, de, flags);
    json row = RunJson(r);
    row["overviews_per_detail"] = n;
    row["cycle_s"] = Round(r.stats.detail_cycle.mean_s, 4);
    row["meets_detail_rate"] = r.detail_fps >= rate_hz;
    row["within_link_budget"] = r.mbit_per_s * 1e6 <= budget_bit_per_s;
    if (r.detail_fps >= rate_hz && r.mbit_per_s * 1e6 <= budget_bit_per_s) {
      *largest_n = n;
      *at_largest = r;
    }
    rows.push_back(row);
  }
  return rows;
}

// Why the adaptive choice stopped where it did, in words, with what each constraint alone allows.
std::string Limits(const RunResult& r, const InterleaveOptions& o, const ModeCost& overview,
                   double cpu_scale) {
  const InterleaveStats& s = r.stats;
  const double so = s.switch_to_overview.mean_s, sd = s.switch_to_detail.mean_s,
               to = s.overview_interval.mean_s;
  const double by_rate = 1 + std::floor((1 / o.required_detail_rate_hz - so - sd) / to);
  const double ov_bits =
      8.0 * s.overview_encoded_bytes / std::max<uint64_t>(1, s.overview_encoded_frames);
  const double de_bits =
      8.0 * s.detail_encoded_bytes / std::max<uint64_t>(1, s.detail_encoded_frames);
  // n ov_bits + de_bits <= budget (so + sd + (n - 1) to), solved for n when overviews fit at all.
  const double per_n = ov_bits - o.link_budget_bit_per_s * to;
  const double rest = o.link_budget_bit_per_s * (so + sd - to) - de_bits;
  std::string by_link;
  if (per_n > 0)
    by_link = std::to_string(static_cast<int>(std::floor(rest / per_n)));
  else  // more overviews lower the bit rate: any N from the first that fits
    by_link = rest >= per_n
                  ? "any number"
                  : "at least " + std::to_string(static_cast<int>(std::ceil(rest / per_n)));
  char text[512];
  std::snprintf(text, sizeof(text),
                "N = %d, bound by %s: the detail rate alone would allow %d overviews per detail "
                "(switches %.3f + %.3f s, overviews %.4f s apart), the link budget alone %s "
                "(%.0f kbit an overview, %.0f kbit a detail)",
                r.choice.overviews_per_detail, InterleaveBoundName(r.choice.bound),
                static_cast<int>(by_rate), so, sd, to, by_link.c_str(), ov_bits * 1e-3,
                de_bits * 1e-3);
  std::string limits = text;
  if (r.overviews_dropped > 0) {
    // The scheduler counts what the camera delivers; the worker is what fell behind.
    std::snprintf(text, sizeof(text),
                  "; processing limits the overviews sent: %.1f ms of work an overview against "
                  "%.1f ms between them dropped %llu",
                  overview.total_s(cpu_scale) * 1e3, to * 1e3,
                  static_cast<unsigned long long>(r.overviews_dropped));
    limits += text;
  } else {
    std::snprintf(text, sizeof(text),
                  "; processing keeps up (%.2f ms of work an overview, %.1f ms between them)",
                  overview.total_s(cpu_scale) * 1e3, to * 1e3);
    limits += text;
  }
  return limits;
}

int Main(int argc, char** argv) {
  Flags flags;
  std::string error;
  if (!ParseFlags(argc, argv, &flags, &error)) {
    std::cerr << "kestrel-interleave-bench: " << error << "\n";
    return 2;
  }
  cv::setNumThreads(1);  // one core for the pipeline: the board's other one flies
  sim::World world;
  if (std::string e = sim::LoadWorld(flags.world, &world); !e.empty()) {
    std::cerr << "kestrel-interleave-bench: " << e << "\n";
    return 1;
  }
  const sim::CameraOptions camera_options;  // the twin's UI-1490SE and its camera profile
  sim::CameraSim cam(camera_options, &world, 1);

  InterleaveScheduler probe(InterleaveOptions{});
  const geometry::SensorReadout aoi =
      geometry::AoiAround({0.5 * (kSensorWidthPx - 1), 0.5 * (kSensorHeightPx - 1)},
                          flags.aoi_width_px, flags.aoi_height_px, kSensorWidthPx, kSensorHeightPx);
  if (std::string e = probe.SetDetailAoi(aoi); !e.empty()) {
    std::cerr << "kestrel-interleave-bench: " << e << "\n";
    return 2;
  }
  ModeCost ov, de;
  if (std::string e = MeasureMode(&cam, probe.OverviewSettings(), flags, &ov); !e.empty()) {
    std::cerr << "kestrel-interleave-bench: overview: " << e << "\n";
    return 1;
  }
  if (std::string e = MeasureMode(&cam, *probe.DetailSettings(), flags, &de); !e.empty()) {
    std::cerr << "kestrel-interleave-bench: detail: " << e << "\n";
    return 1;
  }

  CameraModel camera{flags.readout_bytes_per_s, flags.frame_overhead_s, camera_options.to_detail_s,
                     camera_options.to_overview_s};
  const InterleaveOptions adaptive;  // 1 detail/s within 20 Mbit/s
  const double rate_hz = adaptive.required_detail_rate_hz;
  const double budget = adaptive.link_budget_bit_per_s;

  json out;
  out["benchmark"] = "interleave: Figure 7 of single-camera-interleaved-inspection.md for Kestrel";
  out["time"] = "sim time; processing costs measured on this host, one thread";
  out["camera_model"] = {
      {"switch_to_detail_s", camera.to_detail_s},
      {"switch_to_overview_s", camera.to_overview_s},
      {"switch_source", "the paper's camera profile, section 4.2 (twin CameraOptions)"},
      {"frame_interval",
       "max(exposure, readout bytes / readout_bytes_per_s) + frame_overhead_s; the first frame "
       "after a switch comes one interval after the switch time"},
      {"readout_bytes_per_s", camera.readout_bytes_per_s},
      {"readout_source",
       "the paper gives no per-mode frame interval; its full frames reached the board at 2 fps "
       "(section 4.1), taken as the camera-to-board throughput"},
      {"frame_overhead_s", camera.frame_overhead_s},
      {"overview_interval_s", Round(camera.IntervalS(probe.OverviewSettings()), 4)},
      {"detail_interval_s", Round(camera.IntervalS(*probe.DetailSettings()), 4)},
      {"overview_readout", "3840 x 2720 at y 12, binned 4 x 4: 960 x 680 Mono8"},
      {"detail_readout", std::to_string(aoi.width_px) + " x " + std::to_string(aoi.height_px) +
                             " at (" + std::to_string(aoi.offset_x_px) + ", " +
                             std::to_string(aoi.offset_y_px) + "), BayerRG8, unbinned"}};
  const auto mode_json = [&](const ModeCost& m, int quality) {
    return json{{"image", std::to_string(m.width) + " x " + std::to_string(m.height)},
                {"process_ms", Round(m.process_ms)},
                {"encode_ms", Round(m.encode_ms)},
                {"worker_s", Round(m.total_s(flags.cpu_scale), 5)},
                {"jpeg_quality", quality},
                {"jpeg_bytes_mean", Round(m.mean_bytes(), 0)},
                {"raw_mean_level", Round(m.mean_level, 1)}};
  };
  out["processing"] = {
      {"frames",
       "rendered by the twin's CameraSim in resources/worlds/boiler.yaml, hovering 1.5 m from "
       "the south wall's corrosion patch at 4 poses (sensor noise included)"},
      {"cpu_scale", flags.cpu_scale},
      {"overview", mode_json(ov, flags.overview_quality)},
      {"detail", mode_json(de, flags.detail_quality)}};

  int largest = 0;
  RunResult at_largest;
  out["figure7"] = Figure7(aoi, camera, ov, de, flags, rate_hz, budget, &largest, &at_largest);
  out["figure7_largest_n_meeting_1_detail_per_s_within_20_mbit"] = largest;

  const RunResult a = Run(adaptive, aoi, camera, ov, de, flags);
  json adaptive_json = RunJson(a);
  adaptive_json["required_detail_fps"] = rate_hz;
  adaptive_json["link_budget_mbit_per_s"] = budget * 1e-6;
  adaptive_json["choice"] = ChoiceJson(a.choice);
  adaptive_json["measured"] = {
      {"switch_to_detail", TimingJson(a.stats.switch_to_detail)},
      {"switch_to_overview", TimingJson(a.stats.switch_to_overview)},
      {"overview_interval", TimingJson(a.stats.overview_interval)},
      {"detail_cycle", TimingJson(a.stats.detail_cycle)},
      {"window_overview_fps", Round(a.stats.overview_rate_hz)},
      {"window_detail_fps", Round(a.stats.detail_rate_hz)},
      {"window_mbit_per_s", Round(a.stats.encoded_bit_rate_bit_per_s * 1e-6)}};
  adaptive_json["limited_by"] = Limits(a, adaptive, ov, flags.cpu_scale);
  out["adaptive"] = adaptive_json;
  out["target"] = {
      {"requirement", "at 1 detail/s, at least 6 overviews/s within 20 Mbit/s (paper: 6)"},
      {"met", a.detail_fps >= rate_hz && a.overview_fps >= 6 && a.mbit_per_s <= 20}};

  // The adaptive choice at other requirements and budgets: which constraint binds where.
  json sweep = json::array();
  for (double r : {0.5, 1.0, 2.0}) {
    for (double b : {2e6, 5e6, 10e6, 20e6}) {
      InterleaveOptions o;
      o.required_detail_rate_hz = r;
      o.link_budget_bit_per_s = b;
      const RunResult s = Run(o, aoi, camera, ov, de, flags);
      json row = RunJson(s);
      row["required_detail_fps"] = r;
      row["link_budget_mbit_per_s"] = b * 1e-6;
      row["overviews_per_detail"] = s.choice.overviews_per_detail;
      row["bound_by"] = InterleaveBoundName(s.choice.bound);
      row["constraints_met"] = s.choice.constraints_met;
      sweep.push_back(row);
    }
  }
  out["adaptive_sweep"] = sweep;

  // The paper's own crossing: with overviews as far apart as its "at most six at one detail per
  // second" implies (6 fit, 7 do not, given its switch times), the adaptive choice must say 6.
  const double detail_interval_s = camera.IntervalS(*probe.DetailSettings());
  const double room_s = 1 / rate_hz - camera.to_detail_s - camera.to_overview_s - detail_interval_s;
  CameraModel paper = camera;
  paper.overview_interval_override_s = 0.5 * (room_s / 7 + room_s / 6);
  const RunResult p = Run(adaptive, aoi, paper, ov, de, flags);
  out["paper_timing_check"] = {
      {"overview_interval_s", Round(paper.overview_interval_override_s, 4)},
      {"why",
       "midpoint of the overview intervals for which 6 overviews fit a 1 s cycle and 7 do not"},
      {"choice", ChoiceJson(p.choice)},
      {"achieved", RunJson(p)}};

  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace kestrel::agent::camera

int main(int argc, char** argv) {
  try {
    return kestrel::agent::camera::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "kestrel-interleave-bench: " << e.what() << "\n";
    return 1;
  }
}
