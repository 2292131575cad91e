name: ex6-strategy-comparison
description: >-
  Paper Example 6 (Sec. 5.3, Fig. 9), the proposed method's scenario for the comparison with
  APF, DP and RG: target moves along +y from (7, 6) at 0.2 m/s; the pursuer starts at (3, 3)
  and must intercept at T_int = 8 s with v_max = 2 m/s; one obstacle starts at (5, 5) at
  0.2 m/s with 0.1 m/s^2 along its motion; MSM 0.5 m. Chosen (not in the paper): the
  obstacle's heading is 225 deg, i.e. it comes down towards the pursuer start almost
  head-on along the pursuer's straight route to the target's position at T_int (7, 7.6); that
  route passes about 0.2 m from the obstacle's start, and a constant-speed pursuer on it would
  meet the obstacle near t = 2.6 s at about 0.14 m centre distance, well inside the 0.5 m
  margin. Weights w_d = 0.2, w_v = 1, w_b = 0.8 (the values of Example 2(a)); obstacle and pursuer radii 0.2 m each (0.4 < margin 0.5),
  target radius 0.1 m; intercept_radius default 0.4 m; solver default N = 50.
mission:
  t_int: 8.0
pursuer:
  start: [3.0, 3.0]
  v_max: 2.0
  radius: 0.2
weights:
  w_d: 0.2
  w_v: 1.0
  w_b: 0.8
target:
  radius: 0.1
  motion: {type: linear, start: [7.0, 6.0], velocity: [0.0, 0.2]}
obstacles:
  - name: accelerating
    radius: 0.2
    margin: 0.5
    motion: {type: linear, start: [5.0, 5.0], speed: 0.2, heading_deg: 225, acceleration: 0.1}
