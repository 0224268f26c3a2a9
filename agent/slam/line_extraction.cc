#include "agent/slam/line_extraction.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "shared/config/yaml_checker.h"

namespace kestrel::agent::slam {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;
constexpr double kTwoPi = 2 * M_PI;
// Breakpoint margin in range σ: 4.2σ of the difference of two ranges, so that noise alone breaks
// a 1000-point wall about once in 40 scans (filter 4 heals those).
constexpr double kBreakpointNoiseSigmas = 6;

// One valid beam as a point in the sensor frame.
struct ScanPoint {
  Eigen::Vector2d p;
  double range_m = 0;
  int beam = 0;
};

// Half-open index range [begin, end) into the scan's points.
struct Part {
  int begin = 0;
  int end = 0;
};

// A segment: one part out of split-and-merge, several after filter 4, in beam order.
struct Segment {
  std::vector<Part> parts;
  LineFeature line;
};

double WrapPi(double a) {
  a = std::fmod(a + M_PI, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - M_PI;
}

double Median3(double a, double b, double c) {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

int CountPoints(const std::vector<Part>& parts) {
  int n = 0;
  for (const Part& q : parts) n += q.end - q.begin;
  return n;
}

// Calls f(point) for every point of parts, in order.
template <typename F>
void ForEachPoint(const std::vector<ScanPoint>& pts, const std::vector<Part>& parts, F&& f) {
  for (const Part& q : parts)
    for (int i = q.begin; i < q.end; ++i) f(pts[i]);
}

// Total least squares over the points of parts (see FitLine).
LineFeature Fit(const std::vector<ScanPoint>& pts, const std::vector<Part>& parts,
                double range_sigma_m) {
  LineFeature line;
  const int n = CountPoints(parts);
  if (n < 2) return line;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  ForEachPoint(pts, parts, [&](const ScanPoint& s) { c += s.p; });
  c /= n;
  // Central moments: differences of raw sums would lose digits far from the sensor.
  double sxx = 0, sxy = 0, syy = 0;
  ForEachPoint(pts, parts, [&](const ScanPoint& s) {
    const Eigen::Vector2d d = s.p - c;
    sxx += d.x() * d.x();
    sxy += d.x() * d.y();
    syy += d.y() * d.y();
  });
  if (!(sxx + syy > 1e-18)) return line;  // all points coincide
  // The line runs along the scatter's major axis; its normal is the minor axis.
  const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);
  Eigen::Vector2d normal(-std::sin(theta), std::cos(theta));
  double r = normal.dot(c);
  if (r < 0) normal = -normal, r = -r;
  const double alpha = Acos2(Eigen::Vector2d::UnitX(), normal);
  normal = Eigen::Vector2d(std::cos(alpha), std::sin(alpha));  // consistent with alpha
  // Counter-clockwise along the line: the direction a counter-clockwise sweep moves on it.
  const Eigen::Vector2d along(-normal.y(), normal.x());

  // First-order propagation of range noise through the fit (Arras & Siegwart 1997; Pfister et al.
  // 2003): Σ = A⁻¹ B A⁻¹ with A = Σ g gᵀ, B = Σ σᵢ² g gᵀ, g = ∂(n·p − r)/∂(r, α) = (−1, tᵢ) and
  // σᵢ = σ_range · (n·uᵢ), the range noise seen along the normal.
  // A and B are symmetric; their distinct entries as sums.
  double a00 = 0, a01 = 0, a11 = 0, b00 = 0, b01 = 0, b11 = 0;
  double sum_e2 = 0, t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  const double var = range_sigma_m * range_sigma_m;
  ForEachPoint(pts, parts, [&](const ScanPoint& s) {
    const double along_normal = normal.dot(s.p);
    const double e = along_normal - r;
    const double t = along.dot(s.p);
    sum_e2 += e * e;
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
    a00 += 1;
    a01 -= t;
    a11 += t * t;
    const double cos_incidence = s.range_m > 0 ? along_normal / s.range_m : 1;
    const double w = var * cos_incidence * cos_incidence;
    b00 += w;
    b01 -= w * t;
    b11 += w * t * t;
  });
  Eigen::Matrix2d a, b;
  a << a00, a01, a01, a11;
  b << b00, b01, b01, b11;
  const double det = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  if (!(std::abs(det) > 1e-18)) return line;
  Eigen::Matrix2d a_inv;
  a_inv << a(1, 1), -a(0, 1), -a(1, 0), a(0, 0);
  a_inv /= det;
  line.r_m = r;
  line.alpha_rad = alpha;
  line.covariance = a_inv * b * a_inv;
  line.covariance = 0.5 * (line.covariance + line.covariance.transpose()).eval();
  line.start_m = r * normal + t_min * along;
  line.end_m = r * normal + t_max * along;
  line.point_count = n;
  line.fit_rms_m = std::sqrt(sum_e2 / n);
  return line;
}

// Largest |median of 3 consecutive signed distances| from the line n·p = r over parts, so that a
// lone noisy point does not count as a corner.
double MaxSmoothedResidual(const std::vector<ScanPoint>& pts, const std::vector<Part>& parts,
                           const Eigen::Vector2d& normal, double r) {
  double prev2 = 0, prev1 = 0, worst = 0;
  int k = 0;
  ForEachPoint(pts, parts, [&](const ScanPoint& s) {
    const double e = normal.dot(s.p) - r;
    if (k >= 2) worst = std::max(worst, std::abs(Median3(prev2, prev1, e)));
    prev2 = prev1;
    prev1 = e;
    ++k;
  });
  return worst;
}

Eigen::Vector2d Normal(const LineFeature& line) {
  return Eigen::Vector2d(std::cos(line.alpha_rad), std::sin(line.alpha_rad));
}

// Whether the union of parts is one line by the split criterion; *fit is its fit.
bool FitsOneLine(const std::vector<ScanPoint>& pts, const std::vector<Part>& parts,
                 const LineExtractionOptions& o, LineFeature* fit) {
  *fit = Fit(pts, parts, o.range_sigma_m);
  if (fit->point_count == 0) return false;
  return MaxSmoothedResidual(pts, parts, Normal(*fit), fit->r_m) <= o.split_distance_m;
}

// Prefix sums of the points' moments: the least-squares residual of any index range in O(1).
struct Moments {
  double n = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0;
};

std::vector<Moments> PrefixMoments(const std::vector<ScanPoint>& pts) {
  std::vector<Moments> m(pts.size() + 1);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d& p = pts[i].p;
    m[i + 1] = {m[i].n + 1,
                m[i].x + p.x(),
                m[i].y + p.y(),
                m[i].xx + p.x() * p.x(),
                m[i].xy + p.x() * p.y(),
                m[i].yy + p.y() * p.y()};
  }
  return m;
}

// Sum of squared orthogonal residuals of the best line through points [begin, end).
double ResidualOfRange(const std::vector<Moments>& m, int begin, int end) {
  const Moments& a = m[begin];
  const Moments& b = m[end];
  const double n = b.n - a.n;
  if (n < 3) return 0;
  const double x = b.x - a.x, y = b.y - a.y;
  const double sxx = (b.xx - a.xx) - x * x / n;
  const double sxy = (b.xy - a.xy) - x * y / n;
  const double syy = (b.yy - a.yy) - y * y / n;
  // The scatter matrix's smaller eigenvalue.
  const double half_diff = 0.5 * (sxx - syy);
  return std::max(0.0, 0.5 * (sxx + syy) - std::sqrt(half_diff * half_diff + sxy * sxy));
}

// Iterative end-point fit on the run [begin, end): appends the pieces to *out in beam order.
void SplitRun(const std::vector<ScanPoint>& pts, const std::vector<Moments>& moments, int begin,
              int end, double split_distance_m, std::vector<double>* dist, std::vector<Part>* out) {
  const size_t first_out = out->size();
  std::vector<Part> stack{{begin, end}};
  while (!stack.empty()) {
    const Part q = stack.back();
    stack.pop_back();
    const int n = q.end - q.begin;
    if (n < 3) {
      out->push_back(q);
      continue;
    }
    // Chord between the means of a few end points, so end-point noise does not tilt it.
    const int k = n >= 9 ? 3 : 1;
    Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
    for (int i = 0; i < k; ++i) a += pts[q.begin + i].p, b += pts[q.end - 1 - i].p;
    a /= k;
    b /= k;
    const Eigen::Vector2d chord = b - a;
    const double length = chord.norm();
    if (!(length > 1e-9)) {
      out->push_back(q);
      continue;
    }
    const Eigen::Vector2d m(-chord.y() / length, chord.x() / length);
    for (int i = q.begin; i < q.end; ++i) (*dist)[i] = m.dot(pts[i].p - a);
    double best = -1;
    int at = -1;
    for (int i = q.begin + 1; i < q.end - 1; ++i) {
      const double s = std::abs(Median3((*dist)[i - 1], (*dist)[i], (*dist)[i + 1]));
      if (s > best) best = s, at = i;
    }
    if (!(best > split_distance_m)) {
      out->push_back(q);
      continue;
    }
    // The chord finds a corner but, where a wall runs nearly parallel to it, noise moves the
    // maximum several beams along that wall: place the split where two lines fit best nearby.
    const int window = 3 + n / 8;
    const int lo = std::max(q.begin + 2, at - window), hi = std::min(q.end - 2, at + window);
    double best_residual = std::numeric_limits<double>::infinity();
    for (int i = lo; i <= hi; ++i) {
      const double r = ResidualOfRange(moments, q.begin, i) + ResidualOfRange(moments, i, q.end);
      if (r < best_residual) best_residual = r, at = i;
    }
    stack.push_back({at, q.end});
    stack.push_back({q.begin, at});
  }
  std::sort(out->begin() + first_out, out->end(),
            [](const Part& x, const Part& y) { return x.begin < y.begin; });
}

}  // namespace

double Acos2(const Eigen::Vector2d& i, const Eigen::Vector2d& n) {
  // atan2(det, dot) is the paper's case split on det, better conditioned near 0 and π.
  const double det = i.x() * n.y() - i.y() * n.x();
  double a = std::atan2(det, i.dot(n));
  if (a < 0) a += kTwoPi;
  return a >= kTwoPi ? 0.0 : a;  // -tiny + 2π rounds to 2π
}

LineFeature FitLine(const std::vector<Eigen::Vector2d>& points_m, double range_sigma_m) {
  std::vector<ScanPoint> pts(points_m.size());
  for (size_t i = 0; i < points_m.size(); ++i) {
    pts[i].p = points_m[i];
    pts[i].range_m = points_m[i].norm();
    pts[i].beam = static_cast<int>(i);
  }
  return Fit(pts, {{0, static_cast<int>(pts.size())}}, range_sigma_m);
}

bool ParseLineExtractionOptions(const YAML::Node& section, config::YamlChecker* checker,
                                LineExtractionOptions* out) {
  const std::string w = "lines";
  if (!section.IsDefined()) {  // a missing key of a const map: a node without a mark
    checker->Error("no 'lines' section");
    return false;
  }
  if (!section.IsMap()) {
    checker->Error(section, "lines must be a map");
    return false;
  }
  const size_t errors_before = checker->errors().size();
  checker->OnlyKeys(
      section, w,
      {"range_sigma_m", "breakpoint_min_surface_angle_deg", "split_distance_m", "edge_cut_points",
       "max_hole_fraction", "max_view_range_m", "max_view_incidence_deg", "merge_r_tolerance_m",
       "merge_alpha_tolerance_deg", "merge_gate_sigmas", "min_points", "min_length_m"});
  LineExtractionOptions o = *out;
  auto degrees = [&](const char* key, double min, double max, double* rad) {
    double deg = *rad * kDegPerRad;
    if (checker->NumberIn(section, key, w, min, max, &deg)) *rad = deg / kDegPerRad;
  };
  checker->NumberIn(section, "range_sigma_m", w, 1e-6, 1, &o.range_sigma_m);
  degrees("breakpoint_min_surface_angle_deg", 0.1, 89, &o.breakpoint_min_surface_angle_rad);
  checker->NumberIn(section, "split_distance_m", w, 1e-3, 10, &o.split_distance_m);
  checker->IntegerIn(section, "edge_cut_points", w, 0, 1000, &o.edge_cut_points);
  checker->NumberIn(section, "max_hole_fraction", w, 0, 1, &o.max_hole_fraction);
  checker->NumberIn(section, "max_view_range_m", w, 0.01, 1000, &o.max_view_range_m);
  degrees("max_view_incidence_deg", 0, 90, &o.max_view_incidence_rad);
  checker->NumberIn(section, "merge_r_tolerance_m", w, 0, 10, &o.merge_r_tolerance_m);
  degrees("merge_alpha_tolerance_deg", 0, 180, &o.merge_alpha_tolerance_rad);
  checker->NumberIn(section, "merge_gate_sigmas", w, 0, 100, &o.merge_gate_sigmas);
  checker->IntegerIn(section, "min_points", w, 2, 100000, &o.min_points);
  checker->NumberIn(section, "min_length_m", w, 0, 1000, &o.min_length_m);
  if (checker->errors().size() != errors_before) return false;
  *out = o;
  return true;
}

std::vector<LineFeature> ExtractLines(const drivers::RangeScan& scan,
                                      const LineExtractionOptions& o, LineExtractionStats* stats) {
  LineExtractionStats local;
  LineExtractionStats& st = stats ? *stats : local;
  st = LineExtractionStats();
  std::vector<LineFeature> lines;
  const double increment = scan.angle_increment_rad;
  if (!std::isfinite(increment) || increment == 0 || !std::isfinite(scan.angle_min_rad)) {
    return lines;
  }

  std::vector<ScanPoint> pts;
  pts.reserve(scan.ranges_m.size());
  // Beam directions by rotating the first one step by step (exact to ~1e-13 over 1000s of beams),
  // which saves a sincos per beam.
  const double first = scan.angle_min_rad;
  const Eigen::Vector2d step(std::cos(increment), std::sin(increment));
  Eigen::Vector2d u(std::cos(first), std::sin(first));
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    if (i % 256 == 0) {  // re-anchor now and then so rounding never accumulates
      const double bearing = first + static_cast<double>(i) * increment;
      u = Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
    }
    const double range = scan.ranges_m[i];
    // Written so that NaN fails every test.
    if (range > 0 && range >= scan.range_min_m && range <= scan.range_max_m) {
      pts.push_back({range * u, range, static_cast<int>(i)});
    }
    u = Eigen::Vector2d(u.x() * step.x() - u.y() * step.y(), u.x() * step.y() + u.y() * step.x());
  }
  const int n = static_cast<int>(pts.size());
  st.valid_points = n;
  if (n == 0) return lines;

  // Runs: break where the gap exceeds what a surface at the shallowest accepted angle would leave.
  const double lambda = o.breakpoint_min_surface_angle_rad;
  std::vector<Part> runs;
  int run_begin = 0;
  int ratio_gap = -1;  // beams between neighbours are mostly 1: compute the ratio once per gap
  double ratio = 0;
  for (int i = 1; i <= n; ++i) {
    bool brk = i == n;
    if (!brk) {
      const int gap = pts[i].beam - pts[i - 1].beam;
      const double dphi = gap * std::abs(increment);
      if (gap != ratio_gap && dphi < lambda) {
        ratio = std::sin(dphi) / std::sin(lambda - dphi);
        ratio_gap = gap;
      }
      brk = dphi >= lambda ||
            (pts[i].p - pts[i - 1].p).norm() >
                pts[i - 1].range_m * ratio + kBreakpointNoiseSigmas * o.range_sigma_m;
    }
    if (brk) {
      runs.push_back({run_begin, i});
      run_begin = i;
    }
  }
  st.runs = static_cast<int>(runs.size());

  // Split, then merge adjacent pieces of a run that are one line after all.
  std::vector<double> dist(n);
  const std::vector<Moments> moments = PrefixMoments(pts);
  std::vector<Part> pieces;
  std::vector<Part> merged_run;
  LineFeature scratch;
  for (const Part& run : runs) {
    merged_run.clear();
    SplitRun(pts, moments, run.begin, run.end, o.split_distance_m, &dist, &merged_run);
    for (size_t k = 0; k < merged_run.size(); ++k) {
      if (!pieces.empty() && k > 0 &&
          FitsOneLine(pts, {{pieces.back().begin, merged_run[k].end}}, o, &scratch)) {
        pieces.back().end = merged_run[k].end;
        ++st.merged_adjacent;
      } else {
        pieces.push_back(merged_run[k]);
      }
    }
  }
  st.split_segments = static_cast<int>(pieces.size());

  std::vector<Segment> segments;
  segments.reserve(pieces.size());
  const double cos_max_incidence = std::cos(o.max_view_incidence_rad);
  for (Part q : pieces) {
    // Filter 1: cut the edges.
    const int size = q.end - q.begin;
    const int cut = std::max(0, o.edge_cut_points);
    st.edge_points_cut += std::min(size, 2 * cut);
    q.begin += cut;
    q.end -= cut;
    if (q.end - q.begin < 2) {
      ++st.removed_short;
      continue;
    }
    // Filter 2: too many missing beams within the span.
    const int span = pts[q.end - 1].beam - pts[q.begin].beam + 1;
    if (span - (q.end - q.begin) > o.max_hole_fraction * span) {
      ++st.removed_scattered;
      continue;
    }
    Segment s;
    s.parts = {q};
    s.line = Fit(pts, s.parts, o.range_sigma_m);
    if (s.line.point_count == 0) {
      ++st.removed_short;
      continue;
    }
    // Filter 3: seen from too far or too obliquely, judged at the centroid (n·c = r).
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    ForEachPoint(pts, s.parts, [&](const ScanPoint& p) { c += p.p; });
    c /= s.line.point_count;
    const double centroid_range = c.norm();
    if (centroid_range > o.max_view_range_m ||
        s.line.r_m < cos_max_incidence * centroid_range - 1e-12) {
      ++st.removed_point_of_view;
      continue;
    }
    segments.push_back(std::move(s));
  }

  // Filter 4: merge segments on the same line (a wall interrupted by an obstacle), refitting from
  // the union; the union must also pass the split test, so agreeing (r, α) alone is not enough.
  for (size_t i = 0; i < segments.size(); ++i) {
    for (size_t j = i + 1; j < segments.size();) {
      const LineFeature& a = segments[i].line;
      const LineFeature& b = segments[j].line;
      const double sigma_r = std::sqrt(a.covariance(0, 0) + b.covariance(0, 0));
      const double sigma_alpha = std::sqrt(a.covariance(1, 1) + b.covariance(1, 1));
      bool merge =
          std::abs(a.r_m - b.r_m) <= o.merge_r_tolerance_m + o.merge_gate_sigmas * sigma_r &&
          std::abs(WrapPi(a.alpha_rad - b.alpha_rad)) <=
              o.merge_alpha_tolerance_rad + o.merge_gate_sigmas * sigma_alpha;
      if (merge) {
        std::vector<Part> parts = segments[i].parts;
        parts.insert(parts.end(), segments[j].parts.begin(), segments[j].parts.end());
        std::sort(parts.begin(), parts.end(),
                  [](const Part& x, const Part& y) { return x.begin < y.begin; });
        merge = FitsOneLine(pts, parts, o, &scratch);
        if (merge) {
          segments[i].parts = std::move(parts);
          segments[i].line = scratch;
          segments.erase(segments.begin() + static_cast<std::ptrdiff_t>(j));
          ++st.merged;
          j = i + 1;  // i's line moved: look again at the ones it did not take
          continue;
        }
      }
      ++j;
    }
  }

  // Filter 5: too few points or too short.
  lines.reserve(segments.size());
  for (const Segment& s : segments) {
    if (s.line.point_count < o.min_points ||
        (s.line.end_m - s.line.start_m).norm() < o.min_length_m) {
      ++st.removed_short;
      continue;
    }
    lines.push_back(s.line);
  }
  return lines;
}

}  // namespace kestrel::agent::slam
