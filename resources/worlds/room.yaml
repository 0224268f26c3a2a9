# A small test room: 10 m x 8 m x 3 m with one pillar. The vehicle starts hovering. Used by the
# link and GUI tests, which need a quick, simple world; see boiler.yaml for the reference scenario.
world:
  name: room
  shell: {size_m: [10.0, 8.0, 3.0], material: plain, albedo: 0.6}
  solids:
    - {name: pillar, type: box, center_m: [7.0, 5.5, 1.5], size_m: [0.6, 0.6, 3.0]}
  targets:   # paint only: the camera sees it, the laser does not (the camera orbit test's object)
    - {id: 1, name: corrosion_south, kind: corrosion, wall: y_min, center_m: [5.0, 1.0], size_m: [0.4, 0.3]}
  start: {position_m: [2.0, 2.0, 1.0], yaw_deg: 0}
