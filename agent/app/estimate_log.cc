#include "agent/app/estimate_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace kestrel::agent::app {

EstimateLog::EstimateLog(const std::string& path)
    : log_(path, "the estimate log",
           "time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,x_sigma_m,y_sigma_m,"
           "yaw_sigma_rad,z_sigma_m,state,levels") {}

void EstimateLog::Write(const slam::PoseEstimate& e, size_t levels) {
  if (!log_.ok()) return;
  const Eigen::Vector3d p = e.world_T_body.translation();
  const Eigen::Vector3d& v = e.velocity_world_mps;
  const Eigen::Matrix3d& c = e.planar_covariance;
  char line[512];
  const int n = std::snprintf(
      line, sizeof line,
      "%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.4f,%.4f,%.5f,%.4f,%s,%zu\n",
      ToSeconds(e.time), p.x(), p.y(), p.z(), v.x(), v.y(), v.z(), e.roll_rad, e.pitch_rad,
      e.yaw_rad, std::sqrt(std::max(0.0, c(0, 0))), std::sqrt(std::max(0.0, c(1, 1))),
      std::sqrt(std::max(0.0, c(2, 2))), std::sqrt(std::max(0.0, e.altitude_variance_m2)),
      slam::LocalizationStateName(e.health.state), levels);
  log_.WriteRow(line, n);
}

}  // namespace kestrel::agent::app
