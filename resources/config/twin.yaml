# The digital twin's vehicle: which device files make it up (paths relative to this file). Each
# device file carries its datasheet numbers. `kestrel-agent --twin FILE` loads another list, for
# example one with range_sensors: sensors/leddar_m16.yaml for a tall chamber.
twin:
  vehicle: vehicle/cyberquad_maxi.yaml        # airframe, dynamics, emulated flight controller, battery
  imu: sensors/imu_mikrokopter.yaml
  laser: sensors/hokuyo_utm30lx.yaml
  range_sensors: sensors/leddar_m16.yaml      # up and down: a 21 m chamber needs the Leddar (the paper); or sensors/maxbotix_ez4.yaml
  camera: sensors/camera_ids_ui1490.yaml
  ir_tracking: sensors/wiimote_ir.yaml
  truth_log_rate_hz: 50
