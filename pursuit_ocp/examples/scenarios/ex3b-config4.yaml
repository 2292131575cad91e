name: ex3b-config4
description: >-
  Paper Example 3(b) (Sec. 5.2, Table III), configuration 4: v_max = 1.8 m/s,
  w_b = 1.0 for obstacle 1 and 1.0 for obstacle 2 (paper: RMSTE 0.31 m, CE 8.23 m^2/s, MSM-1
  0.10 m, MSM-2 0.94 m, PV 1.43 m/s; the paper reports this configuration as unsafe). The pursuer starts at (-0.3, -0.5) and must
  intercept at T_int = 10 s an accelerating target that starts at (-0.25, 0.08) at 0.36 m/s;
  obstacle 1 (nearer, faster) moves along an arc from (-0.5, 0.2) at 0.47 m/s; obstacle 2
  (farther, slower) moves along the x-axis from (0.55, 2.39); MSM 0.2 m; w_v = w_d = 1.
  Chosen (not in the paper): the target's "complex trajectory" is three phases: 3 s straight
  at heading 75 deg from 0.36 m/s with 0.04 m/s^2 along its motion, then 4 s on an arc at
  0.48 m/s turning -15 deg/s (heading 75 to 15 deg), then straight at heading 15 deg from
  0.48 m/s with 0.04 m/s^2, reaching about (2.94, 3.01) at t = 10 s. Obstacle 1 keeps a
  constant 0.47 m/s on an arc with initial heading -20 deg and turn rate +15 deg/s (radius
  about 1.8 m), crossing the straight constant-speed pursuer route at about t = 1.7 s.
  Obstacle 2 moves in +x at a constant 0.21 m/s (slower than obstacle 1), crossing that
  route at about t = 8.2 s. Radii: obstacles 0.05 m, pursuer 0.1 m (0.15 < margin 0.2),
  target 0.05 m; default weights.w_b 1 (overridden per obstacle); intercept_radius default
  0.4 m; N = 100 nodes (0.1 s steps) so that margins of 0.2 m are resolved.
mission:
  t_int: 10.0
pursuer:
  start: [-0.3, -0.5]
  v_max: 1.8
  radius: 0.1
weights:
  w_d: 1.0
  w_v: 1.0
  w_b: 1.0
target:
  radius: 0.05
  motion:
    type: phases
    start: [-0.25, 0.08]
    segments:
      - {duration: 3.0, motion: {type: linear, speed: 0.36, heading_deg: 75, acceleration: 0.04}}
      - {duration: 4.0, motion: {type: arc, speed: 0.48, heading_deg: 75, turn_rate_deg: -15}}
      - {duration: 3.0, motion: {type: linear, speed: 0.48, heading_deg: 15, acceleration: 0.04}}
obstacles:
  - name: obstacle-1
    radius: 0.05
    margin: 0.2
    w_b: 1.0
    motion: {type: arc, start: [-0.5, 0.2], speed: 0.47, heading_deg: -20, turn_rate_deg: 15}
  - name: obstacle-2
    radius: 0.05
    margin: 0.2
    w_b: 1.0
    motion: {type: linear, start: [0.55, 2.39], velocity: [0.21, 0.0]}
solver:
  nodes: 100
