# kestrel-agent shipped defaults. Every key is validated at start (see agent/app/parameters.cc for
# ranges and units); `kestrel-agent --config FILE` loads another file.
link:
  port: 47800
  max_datagram_bytes: 1200
  heartbeat_period_s: 0.1
  degraded_after_s: 0.3
  lost_after_s: 1.0
  degraded_loss_percent: 20
telemetry:
  rate_hz: 20
  scan_decimation: 1
control:
  deadman_s: 0.5
  max_speed_mps: 1.0
  max_climb_mps: 0.5
  max_yaw_rate_radps: 1.0
  hold_gain_per_s: 1.0
  takeoff_altitude_m: 1.0
sim:
  physics_rate_hz: 200
  velocity_time_constant_s: 0.3
  vehicle_radius_m: 0.35
  battery_endurance_s: 1200
laser:
  rate_hz: 40
  beams: 1081
  field_of_view_rad: 4.71238898038469  # 270 degrees
  range_min_m: 0.1
  range_max_m: 30.0
  noise_stddev_m: 0.01
