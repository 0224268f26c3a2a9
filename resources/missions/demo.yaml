# A 1.5 m square at 0.5 m/s in the 10 x 8 m room (resources/worlds/room.yaml), starting near
# (2, 2) heading +x and hovering: forward, left, back, right, holding 1 s at each corner.
# Body-frame velocities: the heading does not change, so the square closes where it started.
# Run: kestrel-ocu --headless --mission resources/missions/demo.yaml --key FILE [--host H --port P]
mission:
  - {action: take_control}
  - {action: hold, duration_s: 1}
  - {action: velocity, forward_mps: 0.5, left_mps: 0.0, up_mps: 0.0, yaw_rate_radps: 0.0, duration_s: 3}
  - {action: hold, duration_s: 1}
  - {action: velocity, forward_mps: 0.0, left_mps: 0.5, up_mps: 0.0, yaw_rate_radps: 0.0, duration_s: 3}
  - {action: hold, duration_s: 1}
  - {action: velocity, forward_mps: -0.5, left_mps: 0.0, up_mps: 0.0, yaw_rate_radps: 0.0, duration_s: 3}
  - {action: hold, duration_s: 1}
  - {action: velocity, forward_mps: 0.0, left_mps: -0.5, up_mps: 0.0, yaw_rate_radps: 0.0, duration_s: 3}
  - {action: hold, duration_s: 1}
