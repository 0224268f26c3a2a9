#include "agent/sim/twin.h"

#include <arv.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {
namespace {

using kestrel::testing::SourcePath;
using kestrel::testing::WriteTempFile;

TwinConfig ShippedConfig() {
  TwinConfig c;
  EXPECT_EQ(LoadTwinConfig(SourcePath("resources/config/twin.yaml"), &c), "");
  return c;
}

std::unique_ptr<Twin> MakeTwin(const std::string& world, uint64_t seed) {
  std::string error;
  auto t = Twin::Create(SourcePath("resources/worlds/" + world + ".yaml"), ShippedConfig(), seed,
                        &error);
  EXPECT_TRUE(t) << error;
  return t;
}

// A fixed command sequence: spin up, climb off the platform, tilt forward.
void Fly(Twin* twin, double seconds, std::vector<drivers::RangeScan>* scans) {
  const drivers::FlightControllerStatus s = twin->flight_controller().Status();
  for (int ms = 5; ms <= seconds * 1000; ms += 5) {
    drivers::AttitudeCommand c;
    c.thrust_n = ms < 2000 ? s.hover_thrust_n * 1.15 : s.hover_thrust_n;
    c.pitch_rad = ms > 2000 && ms < 2500 ? 0.05 : 0.0;
    twin->flight_controller().Command(c);
    twin->AdvanceTo(Time{std::chrono::milliseconds(ms)});
    while (auto scan = twin->laser().TakeScan()) scans->push_back(*scan);
  }
}

TEST(TwinTest, ShippedConfigLoadsEveryDevice) {
  const TwinConfig c = ShippedConfig();
  EXPECT_DOUBLE_EQ(c.vehicle.size_m.x(), 0.69);
  EXPECT_EQ(c.laser.beams, 1081);
  EXPECT_GE(c.vehicle.physics_rate_hz, 500);
  EXPECT_EQ(c.range_sensors.model,
            RangeSensorModel::kLeddar);  // a 21 m chamber: the paper's choice
  EXPECT_GE(c.ir_tracking.cameras.size(), 2u);
}

TEST(TwinTest, StartsLandedOnTheBoilerPlatformAndEverySensorRunsAtItsRate) {
  auto twin = MakeTwin("boiler", 1);
  ASSERT_TRUE(twin);
  EXPECT_TRUE(twin->truth().on_ground);
  EXPECT_NEAR(twin->truth().position_world.z(), 5.10, 0.02);
  int scans = 0, imu = 0, down = 0, up = 0;
  size_t ir = 0;
  std::vector<TimedInputReport> reports;
  for (int ms = 5; ms <= 2000; ms += 5) {
    twin->AdvanceTo(Time{std::chrono::milliseconds(ms)});
    while (twin->laser().TakeScan()) ++scans;
    imu += static_cast<int>(twin->imu().TakeSamples().size());
    if (twin->range_down().TakeReading()) ++down;
    if (twin->range_up().TakeReading()) ++up;
    twin->ir_tracking().TakeReports(0, &reports);
    ir += reports.size();
  }
  EXPECT_NEAR(scans, 80, 1);  // 40 Hz
  EXPECT_NEAR(imu, 400, 1);   // 200 Hz
  EXPECT_NEAR(down, 100, 1);  // 50 Hz (Leddar M16)
  EXPECT_NEAR(up, 100, 1);
  EXPECT_NEAR(static_cast<double>(ir), 200, 2);  // 100 Hz
  EXPECT_EQ(twin->physics_steps(), 2000u);       // 1 kHz
  // Resting on the platform with the motors off: nothing moved, nothing was hit.
  EXPECT_TRUE(twin->truth().on_ground);
  EXPECT_TRUE(twin->dynamics().contacts().empty());
}

TEST(TwinTest, SameSeedIsBitIdenticalAndAnotherSeedDiffers) {
  std::vector<drivers::RangeScan> a_scans, b_scans, c_scans;
  auto a = MakeTwin("boiler", 7), b = MakeTwin("boiler", 7), c = MakeTwin("boiler", 8);
  Fly(a.get(), 3, &a_scans);
  Fly(b.get(), 3, &b_scans);
  Fly(c.get(), 3, &c_scans);
  ASSERT_EQ(a_scans.size(), b_scans.size());
  ASSERT_GT(a_scans.size(), 100u);
  for (size_t i = 0; i < a_scans.size(); ++i) {
    ASSERT_EQ(a_scans[i].ranges_m.size(), b_scans[i].ranges_m.size());
    ASSERT_EQ(std::memcmp(a_scans[i].ranges_m.data(), b_scans[i].ranges_m.data(),
                          a_scans[i].ranges_m.size() * 4),
              0)
        << "scan " << i;
  }
  const BodyState &sa = a->truth(), &sb = b->truth(), &sc = c->truth();
  EXPECT_EQ(std::memcmp(sa.position_world.data(), sb.position_world.data(), 3 * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(sa.velocity_world.data(), sb.velocity_world.data(), 3 * sizeof(double)), 0);
  // The vehicle really flew: off the platform and forward.
  EXPECT_GT(sa.position_world.z(), 5.3);
  EXPECT_FALSE(sa.on_ground);
  // Another seed: another pitch bias, other noise.
  EXPECT_NE(sa.position_world, sc.position_world);
  EXPECT_NE(a->flight_controller_sim().pitch_bias_rad(),
            c->flight_controller_sim().pitch_bias_rad());
  int differing = 0;
  for (size_t i = 0; i < a_scans[10].ranges_m.size(); ++i) {
    const float x = a_scans[10].ranges_m[i], y = c_scans[10].ranges_m[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) ++differing;
  }
  EXPECT_GT(differing, 500);
}

TEST(TwinTest, TheLaserSeesTheBoilerAroundThePlatform) {
  auto twin = MakeTwin("boiler", 3);
  std::vector<drivers::RangeScan> scans;
  Fly(twin.get(), 1, &scans);
  ASSERT_FALSE(scans.empty());
  const drivers::RangeScan& s = scans.back();
  // Facing +y from (3.8, 5.3): straight ahead the y_max wall's tube crests 5.67 m away, minus the
  // banister's rails when the beam meets them (the scan plane is 15 cm above the body).
  const size_t ahead = s.ranges_m.size() / 2;
  ASSERT_TRUE(std::isfinite(s.ranges_m[ahead]));
  EXPECT_GT(s.ranges_m[ahead], 1.0f);
  EXPECT_LT(s.ranges_m[ahead], 5.8f);
  // Beam +90° points left, which is -x when facing +y: the x_min wall's tube crests, 3.77 m away.
  const size_t left = ahead + 360;  // +90° at 0.25° per beam
  EXPECT_NEAR(s.ranges_m[left], 3.77, 0.15);
}

// The inspection camera is reachable through the real Aravis API and renders the boiler while the
// twin runs (the frames' content against the pinhole model is tested in aravis_fake_camera_test).
TEST(TwinTest, TheCameraServesTheBoilerThroughAravis) {
  std::string error;
  auto twin = Twin::Create(SourcePath("resources/worlds/boiler.yaml"), ShippedConfig(), 4, &error,
                           /*with_camera=*/true);
  ASSERT_TRUE(twin) << error;
  ASSERT_TRUE(twin->camera());
  ArvCamera* cam = twin->camera()->camera();
  ASSERT_TRUE(cam);
  GError* err = nullptr;
  gint w = 0, h = 0;
  arv_camera_get_sensor_size(cam, &w, &h, &err);
  ASSERT_FALSE(err);
  EXPECT_EQ(w, 3840);
  EXPECT_EQ(h, 2748);
  arv_camera_set_binning(cam, 4, 4, &err);
  if (!err) arv_camera_set_region(cam, 0, 3, 960, 680, &err);
  if (!err) arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_MONO_8, &err);
  if (!err) arv_camera_set_exposure_time(cam, 20000, &err);
  if (!err) arv_camera_set_frame_rate(cam, 50, &err);
  ASSERT_FALSE(err) << err->message;
  ArvStream* stream = arv_camera_create_stream(cam, nullptr, nullptr, &err);
  ASSERT_TRUE(stream);
  for (int i = 0; i < 3; ++i) arv_stream_push_buffer(stream, arv_buffer_new_allocate(960 * 680));
  // Run the twin in real-time-ish steps until a rendered frame of the readout arrives.
  double mean = 0;
  bool rendered = false;
  Time now{};
  for (int attempt = 0; attempt < 200 && !rendered; ++attempt) {
    now += std::chrono::milliseconds(10);
    twin->AdvanceTo(now);
    ArvBuffer* b = arv_stream_timeout_pop_buffer(stream, 20000);
    if (!b) continue;
    gint x, y, bw, bh;
    arv_buffer_get_image_region(b, &x, &y, &bw, &bh);
    if (arv_buffer_get_status(b) == ARV_BUFFER_STATUS_SUCCESS && bw == 960 && bh == 680 &&
        twin->camera()->stats().frames_rendered > 0) {
      const uint8_t* data = static_cast<const uint8_t*>(arv_buffer_get_data(b, nullptr));
      double sum = 0;
      for (int p = 0; p < 960 * 680; ++p) sum += data[p];
      mean = sum / (960 * 680);
      rendered = mean > 0;
    }
    arv_stream_push_buffer(stream, b);
  }
  // The fill waits for sim time: released first, the stream's thread ends.
  twin->camera()->Close();
  g_object_unref(stream);
  EXPECT_TRUE(rendered) << twin->camera()->last_error();
  EXPECT_GT(mean, 1.0) << "the LEDs light the wall 5.7 m ahead";
}

TEST(TwinTest, TruthLogRecordsPoseAndHiddenSensorTruth) {
  auto twin = MakeTwin("boiler", 2);
  const std::string path = WriteTempFile("");
  {
    TruthLog log(path);
    ASSERT_TRUE(log.ok());
    twin->SetTruthLog(&log);
    std::vector<drivers::RangeScan> scans;
    Fly(twin.get(), 1, &scans);
    EXPECT_NEAR(static_cast<double>(log.rows()), 50, 1);  // 50 Hz
  }
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("time_s,x_m,y_m,z_m,", 0), 0u);
  EXPECT_NE(header.find("pitch_bias_rad"), std::string::npos);
  EXPECT_NE(header.find("range_down_true_m"), std::string::npos);
  std::getline(in, row);
  EXPECT_EQ(row.rfind("0.0010,3.80000,5.30000,5.10000,", 0), 0u) << row;  // on the platform
  EXPECT_FALSE(TruthLog("/nonexistent/dir/truth.csv").ok());
}

TEST(TwinTest, BadDeviceFilesAreErrorsNamingFileAndLine) {
  TwinConfig c;
  std::string e = LoadTwinConfig(WriteTempFile("twin: {vehicle: nowhere.yaml}\n"), &c);
  EXPECT_NE(e.find("twin needs 'imu'"), std::string::npos) << e;
  const std::string bad_laser = WriteTempFile("laser:\n  beams: 1081\n  range_max_m: -3\n");
  const std::string config = WriteTempFile(
      "twin:\n  vehicle: " + SourcePath("resources/config/vehicle/cyberquad_maxi.yaml") +
      "\n  imu: " + SourcePath("resources/config/sensors/imu_mikrokopter.yaml") + "\n  laser: " +
      bad_laser + "\n  range_sensors: /nonexistent/sonar.yaml\n  camera: x.yaml\n  ir_tracking: " +
      SourcePath("resources/config/sensors/wiimote_ir.yaml") + "\n");
  e = LoadTwinConfig(config, &c);
  EXPECT_NE(e.find(bad_laser + ":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("/nonexistent/sonar.yaml: cannot read the file"), std::string::npos) << e;
  std::string error;
  EXPECT_FALSE(Twin::Create("/nonexistent/world.yaml", ShippedConfig(), 1, &error));
  EXPECT_NE(error.find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::agent::sim
