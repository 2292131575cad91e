name: ex3a-closed-loop-n50
description: >-
  Base of sweeps/ex3a-closed-loop-scaling.yaml: scenarios/ex3a-closed-loop-12.yaml (paper
  Example 3(a) flown closed loop, shrinking horizon, Neville intent, simulated unicycle) with
  N = 50 nodes instead of 100, so that a mission takes about 1 s instead of 4 s and a
  24-point scaling measurement stays short. Everything else is that scenario's.
mission:
  t_int: 8.0
pursuer:
  start: [0.08, 1.54]
  heading_deg: -90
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
  nodes: 50
controller:
  mode: shrinking
  replan_period: 0.8
  sample_period: 0.4
  intent: {method: neville, degree: 2, window: 4}
robot:
  kind: unicycle
  seed: 0
