# kestrel-agent shipped defaults. Every key is validated at start (see agent/app/parameters.cc for
# ranges and units); `kestrel-agent --config FILE` loads another file. The twin's vehicle and sensors
# are described by their own device files (resources/config/twin.yaml).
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
  takeoff_altitude_m: 1.0
  rate_hz: 200
  position_p_per_s: 1.2          # the paper's cascade: position (outer) ...
  brake_mps2: 1.0
  yaw_p_per_s: 1.5
  velocity_p_rad_per_mps: 0.3    # ... velocity to attitude (inner)
  velocity_i_rad_per_m: 0.06
  max_accel_mps2: 1.5            # the reference ramps: a stick's step overshot by a quarter
  max_tilt_rad: 0.3
  bias_learning_s: 4.0           # pitch bias learned while hovering after each takeoff
  goto_tolerance_m: 0.10
  return_speed_mps: 0.5
collision:
  mode: 1                        # 0 ALARM, 1 AVOID
  sectors: 6
  ttc_max_s: 3.0
  thrust_od_mps: 0.5
  d_min_m: 0.5
  hull_margin_m: 0.08            # around the hull: it tilts to brake, and overshoots its stop
  braking_decel_mps2: 1.5
  response_time_s: 0.3
  obstacle_headway_s: 1.0        # an oncoming obstacle is kept this much of its speed farther off
  blind_max_speed_mps: 0.3       # slow backing (hold corrections); a retreat from an obstacle may go faster
failsafe:
  link_hold_after_s: 0.75
  link_action_after_s: 30
  link_lost_return: 1
  battery_low_percent: 30
  battery_critical_percent: 15
  battery_critical_return: 1
  localization_lost_after_s: 0.5
camera:                          # used with --camera (docs/camera.md)
  overviews_per_detail: 0        # 0: adaptive, the largest N meeting the detail rate and the budget
  detail_rate_hz: 1.0
  link_budget_mbps: 20.0
  overview_exposure_us: 2000
  detail_exposure_us: 10000
  detail_width_px: 600
  detail_height_px: 480
  overview_jpeg_quality: 80
  detail_jpeg_quality: 90
