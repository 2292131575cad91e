name: ex3c-multiphase
description: >-
  Paper Example 3(c) (Sec. 5.2, Fig. 8): shrinking-horizon control in a multi-phase scenario,
  interception at T_int = 19.36 s. The target starts at (1, 4) at 0.34 m/s and changes course
  without notice at 2.96 s and again at 8.96 s. Phase 1 (0-2.96 s): a static obstacle at
  (-0.5, 2) is avoided with steering weight 0.3 and a moderate velocity barrier of 1 m/s.
  Phase 2 (2.96-8.96 s): a second obstacle starts from (-0.75, 0) and accelerates towards the
  pursuer; the velocity barrier is reduced to 0.5 m/s, steering weights unchanged. Phase 3
  (from 8.96 s): the static obstacle starts moving on an arc at 0.36 m/s and speeds up to
  0.5 m/s after 4 s; the second obstacle slows down, turns and keeps 0.7 m/s along +x; the
  barrier is raised to 1.8 m/s and the steering weights are unequal as in configuration 3 of
  Table III (0.2 for the faster second obstacle, 2.0 for the slower arc obstacle).
  Chosen (not in the paper): the pursuer starts at (-1.2, 0.2) heading 70 deg; target phase 1
  heading 200 deg, phase 2 heading 300 deg at 0.30 m/s, phase 3 heading 20 deg from 0.30 m/s
  with 0.01 m/s^2 along its motion, ending at about (4.4, 3.4); the second obstacle waits at
  (-0.75, 0) until 2.96 s, then heads 40 deg from 0.2 m/s with 0.12 m/s^2 (0.92 m/s at
  8.96 s) before slowing to 0.7 m/s along +x; the arc obstacle turns +10 deg/s, starting
  heading 0 deg. Margins 0.3 m, radii 0.05 m (pursuer 0.1 m); w_d = 1, w_v = 1;
  schedule changes at the target's course changes (2.96 s, 8.96 s); replanning every 0.8 s
  with 0.4 s camera sampling (controller and robot otherwise at their defaults); N = 120.
mission:
  t_int: 19.36
pursuer:
  start: [-1.2, 0.2]
  heading_deg: 70
  v_max: 1.0
  radius: 0.1
weights:
  w_d: 1.0
  w_v: 1.0
  w_b: 0.3
target:
  radius: 0.05
  motion:
    type: phases
    start: [1.0, 4.0]
    segments:
      - {duration: 2.96, motion: {type: linear, speed: 0.34, heading_deg: 200}}
      - {duration: 6.0, motion: {type: linear, speed: 0.30, heading_deg: 300}}
      - {duration: 10.4, motion: {type: linear, speed: 0.30, heading_deg: 20, acceleration: 0.01}}
obstacles:
  - name: static-then-arc
    radius: 0.05
    margin: 0.3
    motion:
      type: phases
      start: [-0.5, 2.0]
      segments:
        - {duration: 8.96, motion: {type: static}}
        - {duration: 4.0, motion: {type: arc, speed: 0.36, heading_deg: 0, turn_rate_deg: 10}}
        - {duration: 7.0, motion: {type: arc, speed: 0.5, heading_deg: 40, turn_rate_deg: 10}}
  - name: accelerating
    radius: 0.05
    margin: 0.3
    motion:
      type: phases
      start: [-0.75, 0.0]
      segments:
        - {duration: 2.96, motion: {type: static}}
        - {duration: 6.0, motion: {type: linear, speed: 0.2, heading_deg: 40, acceleration: 0.12}}
        - {duration: 10.4, motion: {type: linear, velocity: [0.7, 0.0]}}
controller:
  mode: shrinking
  replan_period: 0.8
  sample_period: 0.4
  schedule:
    - {t: 2.96, v_max: 0.5}
    - {t: 8.96, v_max: 1.8, w_b: {static-then-arc: 2.0, accelerating: 0.2}}
solver:
  nodes: 120
