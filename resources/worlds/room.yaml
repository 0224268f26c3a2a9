# The minimal simulation's room: 10 m x 8 m x 3 m with one pillar. The vehicle starts hovering.
world:
  name: room
  room: {size_x_m: 10.0, size_y_m: 8.0, height_m: 3.0}
  obstacles:
    - {name: pillar, type: box, center_m: [7.0, 5.5], size_m: [0.6, 0.6]}
  start: {position_m: [2.0, 2.0, 1.0], yaw_deg: 0}
