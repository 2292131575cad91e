name: ex1-static-obstacle
description: >-
  Paper Example 1 (Sec. 5.2, Fig. 4), black curve: avoiding a static obstacle by steering
  (w_b raised to 0.8 with v_max = 0.8 m/s, w_v = 1, w_d = 0.2). Target starts at the workspace
  midpoint (0, 0) and accelerates along a circular arc to about (-1.56, 0.79) at T_int = 5 s.
  Chosen (not in the paper): the arc is one circle of radius about 1.93 m through (0, 0) and
  (-1.56, 0.79), started at heading 180 deg and turning clockwise (bulging away from the
  obstacle, so the target itself passes about 0.43 m from it); the acceleration is five 1-s arc
  phases on that circle with speed 0.18, 0.27, 0.36, 0.45, 0.54 m/s (curvature -29.6 deg/m, so
  turn rate = -29.6 * speed deg/s), ending at (-1.552, 0.778) at t = 5 s. Obstacle radius
  0.2 m (paper); pursuer radius 0.15 m, target radius 0.1 m and safety margin 0.4 m
  (> 0.2 + 0.15) are chosen, as the paper gives no MSM for this example; intercept_radius is
  the default 0.4 m; nodes are the solver default.
mission:
  t_int: 5.0
pursuer:
  start: [1.0, 0.2]
  v_max: 0.8
  radius: 0.15
weights:
  w_d: 0.2
  w_v: 1.0
  w_b: 0.8
target:
  radius: 0.1
  motion:
    type: phases
    start: [0.0, 0.0]
    segments:
      - {duration: 1.0, motion: {type: arc, speed: 0.18, heading_deg: 180.0, turn_rate_deg: -5.33}}
      - {duration: 1.0, motion: {type: arc, speed: 0.27, heading_deg: 174.67, turn_rate_deg: -7.99}}
      - {duration: 1.0, motion: {type: arc, speed: 0.36, heading_deg: 166.68, turn_rate_deg: -10.66}}
      - {duration: 1.0, motion: {type: arc, speed: 0.45, heading_deg: 156.02, turn_rate_deg: -13.32}}
      - {duration: 1.0, motion: {type: arc, speed: 0.54, heading_deg: 142.70, turn_rate_deg: -15.98}}
obstacles:
  - name: island
    radius: 0.2
    margin: 0.4
    motion: {type: static, position: [-0.5, 0.5]}
