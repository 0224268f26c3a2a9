# The agent's localization (agent/slam/): planar FastSLAM, velocity EKF, altitude with levels.
# Defaults are the code's (agent/slam/*.h); the values here are the ones we fly.
localization:
  laser_position_body_m: [0, 0, 0.15]   # sensors/hokuyo_utm30lx.yaml
  range_down_offset_m: 0.10             # sensors/leddar_m16.yaml: 10 cm below the body centre
  range_up_offset_m: 0.10
  prior_sigma_m: 0.01                   # the scan's motion prior: velocity estimate × dt, gyro yaw
  prior_sigma_per_m: 0.2
  prior_sigma_deg: 0.25
  prior_sigma_per_rad: 0.1
  slam_sigma_m: 0.01
  slam_sigma_deg: 0.3
  cloud_voxel_m: 0.10
  cloud_max_points: 200000
  slam:
    particles: 10                     # kestrel-slam-bench: about 1.5 ms of CPU a scan; 30 particles about 5 ms
    proposal: scan_match
    layer_height_m: 1.5               # a map per 1.5 m of altitude: another floor, a burner row, the hopper
    lines:
      split_distance_m: 0.08            # above the 30 mm tube ripple
    walls:
      new_landmark_gate: 3.0
    grid:
      resolution_m: 0.05
    matcher:
      max_search_m: 1.5
  velocity_ekf: {vx_noise_mps_per_sqrt_s: 0.5, vy_noise_mps_per_sqrt_s: 0.5}  # control flies on it: a 0.05 random walk lagged 0.35 s and made the position hold ring
  altitude_estimator:
    accel_noise_mps2_per_sqrt_hz: 0.03  # the IMU is good (50 µg/√Hz); a looser filter follows a hopper's slope
    accel_bias_random_walk_mps2_per_sqrt_s: 0.001  # its bias wanders 0.1 mg/√s; 0 here and in initial_accel_bias_stddev_mps2: the paper's (z, v_z) filter
