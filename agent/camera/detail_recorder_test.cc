#include "agent/camera/detail_recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

namespace fs = std::filesystem;

// A fresh temporary folder per test, removed afterwards.
class DetailRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "kestrel_recorder_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    root_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(root_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(root_, ec);
  }

  DetailRecorderOptions Options() const {
    DetailRecorderOptions options;
    options.archive_dir = (root_ / "archive").string();
    return options;
  }

  fs::path root_;
};

// Noise, so a lossy or channel-swapping path cannot pass the byte comparison.
Image NoiseImage(int width, int height, int channels, uint32_t seed) {
  Image image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.data.resize(image.bytes());
  std::mt19937 rng(seed);
  for (uint8_t& b : image.data) b = static_cast<uint8_t>(rng());
  return image;
}

FrameMetadata DetailMetadata(const Image& image, uint64_t frame_id) {
  FrameMetadata m;
  m.frame_id = frame_id;
  m.capture_time = Time(1'234'567'890'123 + static_cast<int64_t>(frame_id));
  m.mode = FrameMode::kDetail;
  m.SetWorldTCamera(Eigen::Translation3d(1.25, -0.5, 2.0) *
                    Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.9, 0.1).normalized()));
  m.readout = {1616, 1134, 600, 480, 1, 1};
  m.exposure_us = 4321.5;
  m.gain_db = 3.25;
  m.stabilization_shift_x_px = -2.5;
  m.stabilization_shift_y_px = 1.0 / 3.0;
  m.stabilization_score = 0.97123;
  m.stabilization_reset = frame_id % 2 == 0;
  m.object_id = 17;
  m.width_px = image.width;
  m.height_px = image.height;
  m.channels = image.channels;
  return m;
}

// Reads a PNG back as camera::Image bytes in RGB order.
std::vector<uint8_t> ReadPngRgb(const std::string& path, int* channels) {
  cv::Mat decoded = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (decoded.empty()) return {};
  if (decoded.channels() == 3) cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
  *channels = decoded.channels();
  return std::vector<uint8_t>(decoded.data, decoded.data + decoded.total() * decoded.channels());
}

void ExpectSameMetadata(const FrameMetadata& a, const FrameMetadata& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.capture_time, b.capture_time);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.camera_position_world_m, b.camera_position_world_m);
  EXPECT_EQ(a.world_R_camera.coeffs(), b.world_R_camera.coeffs());
  EXPECT_EQ(a.pose_valid, b.pose_valid);
  EXPECT_EQ(a.readout, b.readout);
  EXPECT_EQ(a.exposure_us, b.exposure_us);
  EXPECT_EQ(a.gain_db, b.gain_db);
  EXPECT_EQ(a.stabilization_shift_x_px, b.stabilization_shift_x_px);
  EXPECT_EQ(a.stabilization_shift_y_px, b.stabilization_shift_y_px);
  EXPECT_EQ(a.stabilization_score, b.stabilization_score);
  EXPECT_EQ(a.stabilization_reset, b.stabilization_reset);
  EXPECT_EQ(a.object_id, b.object_id);
  EXPECT_EQ(a.width_px, b.width_px);
  EXPECT_EQ(a.height_px, b.height_px);
  EXPECT_EQ(a.channels, b.channels);
}

TEST_F(DetailRecorderTest, WritesLosslessPngsAndAnIndexThatParsesBack) {
  DetailRecorder recorder(Options());
  ASSERT_EQ(recorder.Start("session-1"), "");
  ASSERT_TRUE(recorder.recording());
  EXPECT_EQ(recorder.session_dir(), (root_ / "archive" / "session-1").string());

  std::vector<Image> images = {NoiseImage(600, 480, 3, 1), NoiseImage(600, 480, 3, 2),
                               NoiseImage(61, 37, 1, 3)};
  std::vector<FrameMetadata> metadata;
  for (size_t i = 0; i < images.size(); ++i) {
    metadata.push_back(DetailMetadata(images[i], 100 + i));
    const DetailWriteResult result = recorder.Write(images[i], metadata.back());
    ASSERT_TRUE(result.ok) << result.error;
    EXPECT_FALSE(result.still);
    EXPECT_EQ(result.image_path, recorder.session_dir() + "/" + DetailImageFileName(i + 1, false));
  }
  const std::string session_dir = recorder.session_dir();
  EXPECT_EQ(recorder.Stop(), "");
  EXPECT_FALSE(recorder.recording());

  std::string error;
  const auto records = ReadSessionIndex(session_dir, &error);
  ASSERT_TRUE(records) << error;
  ASSERT_EQ(records->size(), images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    const RecordedFrame& r = (*records)[i];
    EXPECT_EQ(r.image_file, DetailImageFileName(i + 1, false));
    EXPECT_FALSE(r.still);
    ExpectSameMetadata(r.metadata, metadata[i]);
    int channels = 0;
    EXPECT_EQ(ReadPngRgb(session_dir + "/" + r.image_file, &channels), images[i].data) << i;
    EXPECT_EQ(channels, images[i].channels);
  }
  const DetailRecorderStats& stats = recorder.stats();
  EXPECT_EQ(stats.frames_written, 3u);
  EXPECT_EQ(stats.write_failures, 0u);
  EXPECT_EQ(stats.rejected, 0u);
  EXPECT_GT(stats.bytes_written, 2 * images[0].bytes());  // noise does not compress
  EXPECT_EQ(stats.last_error, "");
}

TEST_F(DetailRecorderTest, AStillMarksTheNextDetailFrame) {
  DetailRecorder recorder(Options());
  EXPECT_NE(recorder.RequestStill().find("not recording"), std::string::npos);
  ASSERT_EQ(recorder.Start("s"), "");
  const Image image = NoiseImage(32, 24, 3, 4);
  ASSERT_TRUE(recorder.Write(image, DetailMetadata(image, 1)).ok);
  EXPECT_EQ(recorder.RequestStill(), "");
  EXPECT_EQ(recorder.RequestStill(), "");  // twice before a frame: still one still
  EXPECT_TRUE(recorder.still_pending());
  // An overview does not take the still.
  FrameMetadata overview = DetailMetadata(image, 2);
  overview.mode = FrameMode::kOverview;
  EXPECT_FALSE(recorder.Write(image, overview).ok);
  const DetailWriteResult still = recorder.Write(image, DetailMetadata(image, 3));
  ASSERT_TRUE(still.ok) << still.error;
  EXPECT_TRUE(still.still);
  EXPECT_EQ(fs::path(still.image_path).filename().string(), "detail_000002_still.png");
  EXPECT_FALSE(recorder.still_pending());
  EXPECT_FALSE(recorder.Write(image, DetailMetadata(image, 4)).still);

  std::string error;
  const auto records = ReadSessionIndex(recorder.session_dir(), &error);
  ASSERT_TRUE(records) << error;
  ASSERT_EQ(records->size(), 3u);
  EXPECT_FALSE((*records)[0].still);
  EXPECT_TRUE((*records)[1].still);
  EXPECT_EQ((*records)[1].metadata.frame_id, 3u);
  EXPECT_FALSE((*records)[2].still);
  EXPECT_EQ(recorder.stats().stills_written, 1u);
}

TEST_F(DetailRecorderTest, RefusesAnArchiveThatCannotBeCreated) {
  const fs::path file = root_ / "a_file";
  std::ofstream(file) << "not a folder";
  DetailRecorderOptions options = Options();
  options.archive_dir = (file / "archive").string();
  DetailRecorder recorder(options);
  const std::string error = recorder.Start("s");
  EXPECT_NE(error.find("cannot create archive folder"), std::string::npos) << error;
  EXPECT_NE(error.find(options.archive_dir), std::string::npos) << error;
  EXPECT_FALSE(recorder.recording());

  const Image image = NoiseImage(8, 8, 1, 5);
  const DetailWriteResult result = recorder.Write(image, DetailMetadata(image, 1));
  EXPECT_FALSE(result.ok);
  EXPECT_NE(result.error.find("not recording"), std::string::npos) << result.error;
  EXPECT_EQ(recorder.stats().rejected, 1u);
  EXPECT_EQ(recorder.stats().last_error, result.error);
}

TEST_F(DetailRecorderTest, RefusesAReadOnlyArchive) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  const fs::path archive = root_ / "archive";
  fs::create_directories(archive);
  fs::permissions(archive, fs::perms::owner_read | fs::perms::owner_exec);
  DetailRecorder recorder(Options());
  const std::string error = recorder.Start("s");
  EXPECT_NE(error.find("cannot create session folder"), std::string::npos) << error;
  EXPECT_NE(error.find("ermission denied"), std::string::npos) << error;
  EXPECT_FALSE(recorder.recording());
}

TEST_F(DetailRecorderTest, ADiskFullWriteIsReportedCountedAndLeavesNoTrace) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  DetailRecorder recorder(Options());
  ASSERT_EQ(recorder.Start("s"), "");
  // The next PNG lands on /dev/full, which fails every write with ENOSPC.
  const fs::path trap = fs::path(recorder.session_dir()) / DetailImageFileName(1, false);
  fs::create_symlink("/dev/full", trap);

  const Image image = NoiseImage(64, 48, 3, 6);
  const DetailWriteResult failed = recorder.Write(image, DetailMetadata(image, 1));
  EXPECT_FALSE(failed.ok);
  EXPECT_NE(failed.error.find("frame 1"), std::string::npos) << failed.error;
  EXPECT_NE(failed.error.find(std::strerror(ENOSPC)), std::string::npos) << failed.error;
  EXPECT_NE(failed.error.find(trap.string()), std::string::npos) << failed.error;
  EXPECT_FALSE(fs::exists(fs::symlink_status(trap)));
  EXPECT_EQ(recorder.stats().write_failures, 1u);
  EXPECT_EQ(recorder.stats().last_error, failed.error);

  // Recording goes on with the next frame.
  const DetailWriteResult next = recorder.Write(image, DetailMetadata(image, 2));
  ASSERT_TRUE(next.ok) << next.error;
  std::string error;
  const auto records = ReadSessionIndex(recorder.session_dir(), &error);
  ASSERT_TRUE(records) << error;
  ASSERT_EQ(records->size(), 1u);
  EXPECT_EQ((*records)[0].metadata.frame_id, 2u);
  EXPECT_EQ(recorder.stats().frames_written, 1u);
}

TEST_F(DetailRecorderTest, KeepsTheFreeSpaceReserve) {
  DetailRecorderOptions options = Options();
  options.min_free_space_bytes = std::numeric_limits<uint64_t>::max();
  DetailRecorder recorder(options);
  ASSERT_EQ(recorder.Start("s"), "");
  const Image image = NoiseImage(16, 16, 1, 7);
  const DetailWriteResult result = recorder.Write(image, DetailMetadata(image, 1));
  EXPECT_FALSE(result.ok);
  EXPECT_NE(result.error.find("disk nearly full"), std::string::npos) << result.error;
  EXPECT_EQ(recorder.stats().write_failures, 1u);
  // Only the (empty) index is in the session folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(recorder.session_dir()), {}), 1);
}

TEST_F(DetailRecorderTest, RejectsFramesItShouldNotArchive) {
  DetailRecorder recorder(Options());
  ASSERT_EQ(recorder.Start("s"), "");
  const Image image = NoiseImage(16, 8, 3, 8);
  FrameMetadata overview = DetailMetadata(image, 1);
  overview.mode = FrameMode::kOverview;
  EXPECT_NE(recorder.Write(image, overview).error.find("not a detail frame"), std::string::npos);
  FrameMetadata wrong_size = DetailMetadata(image, 2);
  wrong_size.width_px = 15;
  const DetailWriteResult mismatch = recorder.Write(image, wrong_size);
  EXPECT_NE(mismatch.error.find("frame 2"), std::string::npos) << mismatch.error;
  EXPECT_NE(mismatch.error.find("16x8x3 but its metadata says 15x8x3"), std::string::npos)
      << mismatch.error;
  EXPECT_FALSE(recorder.Write(Image(), DetailMetadata(Image(), 3)).ok);
  EXPECT_EQ(recorder.stats().rejected, 3u);
  EXPECT_EQ(recorder.stats().frames_written, 0u);
}

TEST_F(DetailRecorderTest, SessionsAreNeverMixed) {
  DetailRecorder recorder(Options());
  ASSERT_EQ(recorder.Start("s"), "");
  EXPECT_NE(recorder.Start("t").find("already recording"), std::string::npos);
  EXPECT_EQ(recorder.Stop(), "");
  EXPECT_EQ(recorder.Stop(), "");  // stopping twice is harmless
  const std::string again = recorder.Start("s");
  EXPECT_NE(again.find("exists already"), std::string::npos) << again;
  for (const char* bad : {"", ".", "..", "a/b"}) {
    EXPECT_NE(recorder.Start(bad).find("not a plain folder name"), std::string::npos) << bad;
  }
  EXPECT_EQ(recorder.Start("t"), "");
}

TEST(RecordedFrameTest, TheParserNamesWhatIsWrong) {
  RecordedFrame record;
  record.image_file = "detail_000001.png";
  const std::string good = RecordedFrameToJson(record);
  std::string error;
  ASSERT_TRUE(ParseRecordedFrame(good, &error)) << error;

  EXPECT_FALSE(ParseRecordedFrame("{\"image_file\": ", &error));
  EXPECT_EQ(error, "not valid JSON");

  auto edited = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  EXPECT_FALSE(ParseRecordedFrame(edited("\"frame_id\"", "\"frame_number\""), &error));
  EXPECT_EQ(error, "field frame_id is missing");
  EXPECT_FALSE(ParseRecordedFrame(edited("\"binning_h\":1", "\"binning_h\":\"1\""), &error));
  EXPECT_EQ(error, "field readout.binning_h is not an integer");
  EXPECT_FALSE(ParseRecordedFrame(edited("\"object_id\":0", "\"object_id\":-1"), &error));
  EXPECT_EQ(error, "field object_id is out of range");
  EXPECT_FALSE(ParseRecordedFrame(edited("\"mode\":\"overview\"", "\"mode\":\"zoom\""), &error));
  EXPECT_NE(error.find("'zoom'"), std::string::npos) << error;
  EXPECT_FALSE(ParseRecordedFrame(edited("detail_000001.png", "../../etc/passwd"), &error));
  EXPECT_NE(error.find("not a plain file name"), std::string::npos) << error;
}

TEST(DetailRecorderOptionsTest, InvalidOptionsThrow) {
  DetailRecorderOptions options;
  EXPECT_NE(CheckDetailRecorderOptions(options).find("archive_dir"), std::string::npos);
  EXPECT_THROW(DetailRecorder{options}, std::invalid_argument);
  options.archive_dir = "/tmp/x";
  options.png_compression_level = 12;
  EXPECT_THROW(DetailRecorder{options}, std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::agent::camera
