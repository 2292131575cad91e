name: ex2b-head-on
description: >-
  Paper Example 2(b) (Sec. 5.2, Fig. 6(b)), blue curve: target moves along +y from (7, 6) at
  0.2 m/s; an obstacle comes almost head-on from (6, 6) at 0.2 m/s heading 225 deg, i.e. along
  the pursuer's straight route towards it; MSM 0.5 m; w_d = 0.2, w_v = 1, reduced velocity
  barrier v_max = 1.4 m/s with w_b = 0.6 (paper: RMSTE 1.418 m, CE 8 m^2/s). Chosen (not in
  the paper): obstacle and pursuer radii 0.2 m each (0.4 < margin 0.5), target radius 0.1 m,
  intercept_radius default 0.4 m, solver default N = 50. The obstacle moves exactly along the
  straight route (the line y = x), so the solver has to choose which side to pass on.
mission:
  t_int: 5.0
pursuer:
  start: [3.0, 3.0]
  v_max: 1.4
  radius: 0.2
weights:
  w_d: 0.2
  w_v: 1.0
  w_b: 0.6
target:
  radius: 0.1
  motion: {type: linear, start: [7.0, 6.0], velocity: [0.0, 0.2]}
obstacles:
  - name: oncoming
    radius: 0.2
    margin: 0.5
    motion: {type: linear, start: [6.0, 6.0], speed: 0.2, heading_deg: 225}
