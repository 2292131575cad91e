name: ex2a-closed-loop
description: >-
  Closed-loop (shrinking-horizon) version of ex2a-transverse, shipped for the ROS 2 nodes
  (robot.kind: ros: `pursuit-robot-sim --ros --scenario` this file, then `pursuit-solve` it
  with `--robot ros`): the same scenario, but the planner only sees camera measurements of
  the target and the crossing obstacle (default Neville extrapolation, replans every 0.8 s,
  0.4 s camera sampling, default sensor noise and latency, the default unicycle). Open-loop
  description: target moves along +y from (7, 6) at 0.2 m/s; an obstacle crosses almost at
  right angles from (7, 0) at 2 m/s, heading 135 deg; MSM 0.5 m; w_d = 0.2, w_v = 1,
  w_b = 0.8, v_max = 1.8 m/s; radii 0.2 m (obstacle, pursuer), 0.1 m (target); T_int = 5 s.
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
controller:
  mode: shrinking
robot:
  kind: ros
