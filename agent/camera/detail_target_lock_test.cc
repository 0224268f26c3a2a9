#include "agent/camera/detail_target_lock.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

constexpr int kWidthPx = 520;
constexpr int kHeightPx = 400;

// A stained wall: blurred noise at two scales, 8-bit gray, on a canvas larger than any view;
// made once per seed.
const cv::Mat& Wall(uint64_t seed) {
  static std::map<uint64_t, cv::Mat> walls;
  cv::Mat& made = walls[seed];
  if (!made.empty()) return made;
  const int size_px = 2400;
  cv::RNG rng(seed);
  cv::Mat coarse(size_px, size_px, CV_32F), fine(size_px, size_px, CV_32F);
  rng.fill(coarse, cv::RNG::NORMAL, 0, 1);
  rng.fill(fine, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(coarse, coarse, cv::Size(0, 0), 24);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 5);
  cv::Mat wall = coarse / 0.012 * 30 + fine / 0.056 * 15 + 128;
  wall.convertTo(made, CV_8U);
  return made;
}

// The detail image read from aoi while the wall point w appears on the sensor at w - camera_px,
// optionally with the view stretched horizontally by stretch about the sensor point pivot (an
// oblique view turning), plus sensor noise.
Image View(const cv::Mat& wall, const Eigen::Vector2d& camera_px, const geometry::SensorReadout& aoi,
           double stretch = 1, const Eigen::Vector2d& pivot = Eigen::Vector2d::Zero(),
           int noise_seed = 0) {
  // image pixel y shows sensor point aoi + y, i.e. the wall at camera + (pivot + (s - pivot)/k).
  const double kx = 1 / stretch;
  const double tx = camera_px.x() + pivot.x() * (1 - kx) + aoi.offset_x_px * kx;
  const double ty = camera_px.y() + aoi.offset_y_px;
  const cv::Matx23d wall_from_image(kx, 0, tx, 0, 1, ty);
  cv::Mat frame;
  cv::warpAffine(wall, frame, wall_from_image, cv::Size(aoi.width_px, aoi.height_px),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  if (noise_seed != 0) {
    cv::Mat noise(frame.size(), CV_16S);
    cv::theRNG().state = noise_seed;
    cv::randn(noise, 0, 2);
    cv::Mat sum;
    frame.convertTo(sum, CV_16S);
    sum += noise;
    sum.convertTo(frame, CV_8U);
  }
  Image image;
  image.width = frame.cols;
  image.height = frame.rows;
  image.channels = 1;
  image.data.assign(frame.data, frame.data + image.bytes());
  return image;
}

geometry::SensorReadout AoiCentredOn(const Eigen::Vector2d& sensor_px) {
  geometry::SensorReadout aoi{0, 0, kWidthPx, kHeightPx, 1, 1};
  aoi.offset_x_px = 2 * static_cast<int>(std::lround((sensor_px.x() - 259.5) / 2));
  aoi.offset_y_px = 2 * static_cast<int>(std::lround((sensor_px.y() - 199.5) / 2));
  return aoi;
}

Eigen::Vector2d Offset(const geometry::SensorReadout& aoi) {
  return Eigen::Vector2d(aoi.offset_x_px, aoi.offset_y_px);
}

TEST(DetailTargetLockTest, BadOptionsAreRefused) {
  EXPECT_EQ(ValidateDetailTargetLockOptions({}), "");
  DetailTargetLockOptions o;
  o.patch_px = 16;  // 8 px at level 1
  EXPECT_NE(ValidateDetailTargetLockOptions(o).find("patch_px"), std::string::npos);
  EXPECT_THROW(DetailTargetLock{o}, std::invalid_argument);
  o = {};
  o.min_score = 1;
  EXPECT_NE(ValidateDetailTargetLockOptions(o).find("min_score"), std::string::npos);
  o = {};
  o.max_correction_px = std::nan("");
  EXPECT_NE(ValidateDetailTargetLockOptions(o).find("max_correction_px"), std::string::npos);
  o = {};
  o.search_radius_px = 0;
  EXPECT_NE(ValidateDetailTargetLockOptions(o).find("search_radius_px"), std::string::npos);
}

// The camera moves and the pose's error at the object jumps by up to 50 px from detail to detail:
// the first detail takes the pose's word, every later one finds the object in the image within
// half a pixel, and the correction is the pose's error.
TEST(DetailTargetLockTest, FindsTheObjectWhereThePoseMissesIt) {
  const cv::Mat& wall = Wall(3);
  const Eigen::Vector2d object_wall(1200, 1100);  // where the object is painted on the wall
  DetailTargetLock lock;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> error(-50, 50);
  Eigen::Vector2d correction = Eigen::Vector2d::Zero();
  for (int k = 0; k < 15; ++k) {
    const Eigen::Vector2d camera(-700 + 9.0 * k, -300 - 4.0 * k);  // wall w on the sensor at w - camera
    const Eigen::Vector2d truth = object_wall - camera;
    const Eigen::Vector2d pose_error = k == 0 ? Eigen::Vector2d::Zero()
                                              : Eigen::Vector2d(error(rng), error(rng));
    const Eigen::Vector2d geometric = truth + pose_error;
    const geometry::SensorReadout aoi = AoiCentredOn(geometric + correction);
    const TargetLocation at = lock.Locate(View(wall, camera, aoi, 1, Eigen::Vector2d::Zero(), k + 1), aoi, geometric);
    ASSERT_TRUE(at.object_px) << k;
    const Eigen::Vector2d found = Offset(aoi) + *at.object_px;
    if (k == 0) {
      EXPECT_FALSE(at.matched);
      EXPECT_EQ(at.unmatched_reason, "first detail");
      EXPECT_LT((found - truth).norm(), 1e-9);
      continue;
    }
    EXPECT_TRUE(at.matched) << k << ": " << at.unmatched_reason;
    EXPECT_GT(at.score, 0.9);
    EXPECT_LT((found - truth).norm(), 0.5) << "detail " << k;
    ASSERT_TRUE(lock.correction_px());
    EXPECT_LT((*lock.correction_px() + pose_error).norm(), 0.5);
    correction = *lock.correction_px();
  }
  EXPECT_EQ(lock.counters().matched, 14u);
}

// An orbit at 45° to the wall foreshortens the view by about 13 % per 8° between details: the
// patch still matches, about its centre, drifting by under a pixel a detail.
TEST(DetailTargetLockTest, KeepsTheObjectAsTheViewTurns) {
  const cv::Mat& wall = Wall(5);
  const Eigen::Vector2d object_wall(1200, 1200);
  const Eigen::Vector2d camera(-800, -600);
  const Eigen::Vector2d truth = object_wall - camera;
  const geometry::SensorReadout aoi = AoiCentredOn(truth + Eigen::Vector2d(20, -15));
  DetailTargetLock lock;
  double stretch = 1;
  lock.Locate(View(wall, camera, aoi, stretch, truth, 1), aoi, truth);
  for (int k = 1; k <= 5; ++k) {
    stretch *= 1.13;
    const TargetLocation at = lock.Locate(View(wall, camera, aoi, stretch, truth, k + 1), aoi, truth);
    ASSERT_TRUE(at.matched) << k << ": " << at.unmatched_reason << " score " << at.score;
    EXPECT_GT(at.score, 0.75);
    EXPECT_LT((Offset(aoi) + *at.object_px - truth).norm(), 1.0 * k) << k;
  }
}

// Another wall (the view changed completely), a featureless one, a broken image: not matched,
// said why, and the pose's prediction stands in.
TEST(DetailTargetLockTest, SaysWhyTheImageDidNotLocateTheObject) {
  const Eigen::Vector2d truth(2000, 1400);
  const geometry::SensorReadout aoi = AoiCentredOn(truth);
  const Eigen::Vector2d camera = Eigen::Vector2d(1200, 1200) - truth;
  DetailTargetLock lock;
  EXPECT_EQ(lock.Locate(View(Wall(1), camera, aoi), aoi, std::nullopt).unmatched_reason, "no pose");
  lock.Locate(View(Wall(1), camera, aoi), aoi, truth);
  const TargetLocation other = lock.Locate(View(Wall(2), camera, aoi), aoi, truth);
  EXPECT_FALSE(other.matched);
  EXPECT_EQ(other.unmatched_reason, "low score");
  ASSERT_TRUE(other.object_px);
  EXPECT_LT((Offset(aoi) + *other.object_px - truth).norm(), 1e-9);  // the prediction

  const cv::Mat flat(2400, 2400, CV_8U, cv::Scalar(90));
  lock.Locate(View(flat, camera, aoi), aoi, truth);
  EXPECT_EQ(lock.Locate(View(flat, camera, aoi), aoi, truth).unmatched_reason, "featureless");

  Image broken = View(Wall(1), camera, aoi);
  broken.width = 300;
  const TargetLocation bad = lock.Locate(broken, aoi, truth);
  EXPECT_FALSE(bad.object_px);
  EXPECT_NE(bad.unmatched_reason.find("does not match its AOI"), std::string::npos);

  // The object at the frame's edge: its patch would leave the frame.
  const Eigen::Vector2d edge = Offset(aoi) + Eigen::Vector2d(10, 200);
  lock.Locate(View(Wall(1), camera, aoi), aoi, edge);
  EXPECT_EQ(lock.Locate(View(Wall(1), camera, aoi), aoi, edge).unmatched_reason,
            "patch off the frame");
}

// The image and the pose disagreeing beyond max_correction_px (the localization jumped, or the
// match found something else) drops the correction: the pose's word stands until it agrees again.
TEST(DetailTargetLockTest, AnImplausibleCorrectionIsRefused) {
  DetailTargetLockOptions options;
  options.max_correction_px = 30;
  DetailTargetLock lock(options);
  const cv::Mat& wall = Wall(4);
  const Eigen::Vector2d truth(2000, 1400);
  const Eigen::Vector2d camera = Eigen::Vector2d(1200, 1200) - truth;
  const geometry::SensorReadout aoi = AoiCentredOn(truth);
  lock.Locate(View(wall, camera, aoi), aoi, truth);
  ASSERT_TRUE(lock.Locate(View(wall, camera, aoi), aoi, truth + Eigen::Vector2d(20, 0)).matched);
  EXPECT_LT((*lock.correction_px() - Eigen::Vector2d(-20, 0)).norm(), 0.5);
  const Eigen::Vector2d jumped = truth + Eigen::Vector2d(0, 50);
  const TargetLocation at = lock.Locate(View(wall, camera, aoi), aoi, jumped);
  EXPECT_FALSE(at.matched);
  EXPECT_EQ(at.unmatched_reason, "implausible correction");
  EXPECT_LT((Offset(aoi) + *at.object_px - jumped).norm(), 1e-9);
  EXPECT_FALSE(lock.correction_px());
  EXPECT_EQ(lock.counters().dropped, 1u);
  lock.Reset();
  EXPECT_EQ(lock.Locate(View(wall, camera, aoi), aoi, truth).unmatched_reason, "first detail");
}

}  // namespace
}  // namespace kestrel::agent::camera
