name: lab-experiment
description: >-
  Paper Sec. 5.3, Experimental example 1 (Fig. 10), laboratory set-up in a 2.5 m x 2.5 m
  camera field of view: target robot moves along +x from (0, 0) at 0.1 m/s; obstacle robot
  from (0.3, 1) at 0.05 m/s heading 30 deg; pursuer starts at (0.2, 1.8) with v_max 1.8 m/s
  and intercepts at T_int = 20 s; pursuer radius 0.22 m, target and obstacle radius 0.1 m
  (0.32 < margin 0.4); MSM 0.4 m; interception ball 0.4 m; shrinking-horizon control with a
  0.8 s update period and 0.4 s sampling, as in the experiment. Chosen (not in the paper):
  w_v = 1.0, w_b = 0.02, w_d = 0.15, within the ranges the paper reports
  (0.8-1.2, 0.01-0.04, 0.1-0.2); initial pursuer heading -45 deg (towards the target's
  position at T_int, (2, 0)); intent method and robot left at their defaults (simulated
  unicycle); N = 100 nodes (0.2 s steps) over the 20 s horizon. The first plan has the
  default deadline (controller.first_plan_budget): this 20 s plan, which waits for the
  target most of the horizon, needs 880-4,350 work units to converge unbounded, and within
  the budget's 300 a converged plan or a feasible iterate is adopted at t = 0 on every robot
  seed 0-7 (RMSTE 0.468 m against 0.448 m unbounded, 2026-12-24; it had no deadline before,
  when none was found within the budget).
mission:
  t_int: 20.0
  intercept_radius: 0.4
pursuer:
  start: [0.2, 1.8]
  heading_deg: -45
  v_max: 1.8
  radius: 0.22
weights:
  w_d: 0.15
  w_v: 1.0
  w_b: 0.02
target:
  radius: 0.1
  motion: {type: linear, start: [0.0, 0.0], speed: 0.1, heading_deg: 0}
obstacles:
  - name: robot-obstacle
    radius: 0.1
    margin: 0.4
    motion: {type: linear, start: [0.3, 1.0], speed: 0.05, heading_deg: 30}
controller:
  mode: shrinking
  replan_period: 0.8
  sample_period: 0.4
solver:
  nodes: 100
