# The inspection camera: IDS UI-1490SE (datasheet: Aptina MT9J003 CMOS, 3840 x 2748 px of 1.67 um) behind
# an 8 mm lens, as in single-camera-interleaved-inspection.md (section 4), on a stabilized pan-tilt head.
# Values marked "typical" are not on the datasheet: usual figures for 1.67 um CMOS pixels and inspection LEDs.
camera:
  sensor:
    width_px: 3840             # datasheet
    height_px: 2748            # datasheet
    pixel_pitch_um: 1.67       # datasheet
    quantum_efficiency: 0.5    # typical, at 550 nm
    full_well_e: 6000          # typical; 255 DN at 0 dB gain
    read_noise_e: 3.0          # typical, rms per read-out pixel
    exposure_min_us: 50
    exposure_max_us: 500000
    gain_max_db: 10            # the in-process Aravis fake's GainRaw stops at 10 (1 dB per step)
  lens:
    focal_length_mm: 8         # paper
    f_number: 2.8              # typical for an 8 mm C-mount lens
  profiles:                    # paper, section 4.2: measured time to apply new settings
    to_detail_s: 0.17          # AOI, exposure, image mode
    to_overview_s: 0.19        # the same and binning
    frame_rate_hz: 25          # free-running, in sim time (the Aravis fake's default)
  leds:
    intensity_w_per_sr: 1.5    # each, radiant intensity (typical high-power white LED)
    positions_camera_m: [[-0.06, 0, 0], [0.06, 0, 0]]   # beside the lens (camera frame: x right, y down, z forward)
  mount:
    offset_body_m: [0.30, 0.0, -0.03]   # the head at the front of the vehicle (body frame: x forward, y left, z up)
    tilt_min_deg: -90          # straight down
    tilt_max_deg: 30
    tilt_rate_deg_s: 60
    tilt_initial_deg: 0
    stabilization_limit_deg: 30  # roll and pitch the head cancels
  render:
    max_range_m: 30
    max_blur_samples: 16
    interpolate_binned: true   # overview: rays 2 px apart, interpolated on smooth surfaces
