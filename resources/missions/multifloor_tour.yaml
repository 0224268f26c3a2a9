# Localization benchmark flight in resources/worlds/multifloor.yaml: take off in the corridor, fly
# along it 1.5 m up (over the moving cart's path), climb through the 3 x 3 m slab opening to the
# upper floor, cross it and come back, descend through the opening and land where it started. The
# down sensor sees the floor, the cart, the slab and the upper floor: the levels map must end with
# both floors and the altitude must not jump. Used by tests/bench/localization_sweep.sh.
mission:
  - {action: take_control}
  - {action: takeoff, duration_s: 3}
  - {action: goto, position_m: [1.5, 6.0, 1.5]}
  - {action: goto, position_m: [10.0, 6.0, 1.5]}
  - {action: hold, duration_s: 3}
  - {action: goto, position_m: [10.0, 6.0, 4.5]}          # up through the opening
  - {action: hold, duration_s: 3}
  - {action: goto, position_m: [10.0, 6.0, 4.5], yaw_deg: 90}
  - {action: goto, position_m: [13.0, 6.0, 4.5], yaw_deg: 0}
  - {action: goto, position_m: [17.0, 6.0, 4.5]}
  - {action: hold, duration_s: 3}
  - {action: goto, position_m: [13.0, 4.0, 4.5], yaw_deg: 180}
  - {action: goto, position_m: [10.0, 6.0, 4.5]}
  - {action: hold, duration_s: 3}
  - {action: goto, position_m: [10.0, 6.0, 1.5]}          # down through the opening
  - {action: goto, position_m: [1.5, 6.0, 1.5], yaw_deg: 180}
  - {action: goto, position_m: [1.5, 6.0, 0.6], yaw_deg: 0}
  - {action: land, duration_s: 2}
