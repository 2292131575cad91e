name: ex3a-velocity-barrier-12
description: >-
  Paper Example 3(a) (Sec. 5.2, Fig. 7, Table II), velocity barrier v_max = 1.2 m/s
  (the original 1.5 m/s lowered by 20%; paper: avoids both obstacles, RMSTE 0.82, CE 3.34).
  An accelerating target starts at (0.07, 0.96); the pursuer starts at (0.08, 1.54) and must
  intercept at T_int = 8 s; a static obstacle at (-0.5, 2) and an accelerating obstacle moving
  at 60 deg towards the pursuer's route; MSM 0.2 m; w_d = 1, w_v = 1, steering weights 0.7
  (static) and 1.2 (moving). Chosen (not in the paper): the target accelerates along a
  clockwise-curving path, four 2-s arc phases on a curve of curvature -45 deg/m with speed
  0.10, 0.18, 0.26, 0.34 m/s, initial heading 170 deg, ending at about (-0.98, 2.20) at t = 8 s
  (heading about 90 deg) and passing 0.45 m from the static obstacle; the moving obstacle
  starts at (-0.53, 1.26) at 0.15 m/s heading 60 deg with 0.06 m/s^2 along its motion (always
  faster than the target, 0.63 m/s at t = 8 s), timed to cross the pursuer's straight
  constant-speed route at about t = 2.5 s and to pass 0.34 m from the static obstacle. The
  straight route passes about 0.09 m from the static obstacle. Radii: obstacles 0.05 m,
  pursuer 0.1 m (0.15 < margin 0.2), target 0.05 m; intercept_radius default 0.4 m;
  N = 100 nodes (0.08 s steps) so that margins of 0.2 m are resolved.
mission:
  t_int: 8.0
pursuer:
  start: [0.08, 1.54]
  v_max: 1.2
  radius: 0.1
weights:
  w_d: 1.0
  w_v: 1.0
  w_b: 0.7
target:
  radius: 0.05
  motion:
    type: phases
    start: [0.07, 0.96]
    segments:
      - {duration: 2.0, motion: {type: arc, speed: 0.10, heading_deg: 170.0, turn_rate_deg: -4.5}}
      - {duration: 2.0, motion: {type: arc, speed: 0.18, heading_deg: 161.0, turn_rate_deg: -8.1}}
      - {duration: 2.0, motion: {type: arc, speed: 0.26, heading_deg: 144.8, turn_rate_deg: -11.7}}
      - {duration: 2.0, motion: {type: arc, speed: 0.34, heading_deg: 121.4, turn_rate_deg: -15.3}}
obstacles:
  - name: static
    radius: 0.05
    margin: 0.2
    w_b: 0.7
    motion: {type: static, position: [-0.5, 2.0]}
  - name: moving
    radius: 0.05
    margin: 0.2
    w_b: 1.2
    motion: {type: linear, start: [-0.53, 1.26], speed: 0.15, heading_deg: 60, acceleration: 0.06}
solver:
  nodes: 100
