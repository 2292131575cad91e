name: ex2a-transverse
description: >-
  Paper Example 2(a) (Sec. 5.2, Fig. 5(a)), steering case (blue curve): target moves along +y
  from (7, 6) at 0.2 m/s; an obstacle crosses almost at right angles from (7, 0) at 2 m/s,
  heading 135 deg; MSM 0.5 m; w_d = 0.2, w_v = 1, w_b = 0.8, v_max = 1.8 m/s (the setting
  measured for this toolkit: optimal cost -1.7115 at N = 50, peak v 1.625, MSM about
  0.96 in the paper). Chosen (not in the paper): obstacle and pursuer radii 0.2 m each
  (0.4 < margin 0.5), target radius 0.1 m, intercept_radius default 0.4 m, solver default
  N = 50. Geometry note: the obstacle crosses the line from the start to the target's
  position at T_int, (7, 7), at (3.5, 3.5) at t = 2.47 s; a pursuer driving that line at
  constant speed would be there at t = 0.63 s and never comes closer than 1.82 m to it.
mission:
  t_int: 5.0
pursuer:
  start: [3.0, 3.0]
  v_max: 1.8
  radius: 0.2
weights:
  w_d: 0.2
  w_v: 1.0
  w_b: 0.8
target:
  radius: 0.1
  motion: {type: linear, start: [7.0, 6.0], velocity: [0.0, 0.2]}
obstacles:
  - name: crosser
    radius: 0.2
    margin: 0.5
    motion: {type: linear, start: [7.0, 0.0], speed: 2.0, heading_deg: 135}
