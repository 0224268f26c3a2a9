#include "agent/sim/truth_log.h"

#include <cstdio>

namespace kestrel::agent::sim {

TruthLog::TruthLog(const std::string& path)
    : log_(path, "the truth log",
           "time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,wx_radps,wy_radps,"
           "wz_radps,on_ground,pitch_bias_rad,gyro_bias_x_radps,gyro_bias_y_radps,gyro_bias_z_"
           "radps,accel_bias_x_mps2,accel_bias_y_mps2,accel_bias_z_mps2,range_down_true_m,range_"
           "up_true_m,battery_percent,contacts") {}

void TruthLog::Write(const TruthRow& r) {
  if (!log_.ok()) return;
  char line[640];
  const BodyState& b = r.body;
  const int n = std::snprintf(
      line, sizeof line,
      "%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f,%d,%.6f,%.3e,%.3e,%.3e,%."
      "3e,%.3e,%.3e,%.3f,%.3f,"
      "%.2f,%d\n",
      ToSeconds(b.time), b.position_world.x(), b.position_world.y(), b.position_world.z(),
      b.velocity_world.x(), b.velocity_world.y(), b.velocity_world.z(), b.roll_rad, b.pitch_rad,
      b.yaw_rad, b.angular_velocity_body.x(), b.angular_velocity_body.y(),
      b.angular_velocity_body.z(), b.on_ground ? 1 : 0, r.pitch_bias_rad, r.gyro_bias_radps.x(),
      r.gyro_bias_radps.y(), r.gyro_bias_radps.z(), r.accel_bias_mps2.x(), r.accel_bias_mps2.y(),
      r.accel_bias_mps2.z(), r.range_down_true_m, r.range_up_true_m, r.battery_percent, r.contacts);
  log_.WriteRow(line, n);
}

}  // namespace kestrel::agent::sim
