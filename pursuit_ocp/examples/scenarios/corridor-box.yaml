name: corridor-box
description: >-
  A shaped obstacle (issue 17): a 1.2 m x 0.5 m cart (box) drives a left-hand arc
  across the pursuer's way to the target, turning with its heading
  (shape.orientation: heading). Its representative circle is the box's minimum
  enclosing circle (r_obs = 0.65 m, centred on the box); the scenario asks for a
  clearance of 0.15 m between the bodies instead of a margin, so the margin is
  0.65 + 0.2 + 0.15 = 1.0 m. A low steering weight (w_b 0.01) lets the plan pass
  close: msm 1.007 m (the margin holds), metrics.shape_clearance 0.167 m, the gap the
  pursuer's disc keeps from the true box (>= 0.15 m). Chosen (not from the paper): all of it.
mission:
  t_int: 6.0
pursuer:
  start: [0.0, 0.0]
  heading_deg: 0
  v_max: 1.8
  radius: 0.2
weights:
  w_d: 0.2
  w_v: 1.0
  w_b: 0.01
target:
  radius: 0.1
  motion: {type: linear, start: [6.0, 0.5], velocity: [0.0, 0.1]}
obstacles:
  - name: cart
    clearance: 0.15
    shape: {box: [1.2, 0.5], orientation: heading}
    motion: {type: arc, start: [3.0, -1.6], speed: 0.6, heading_deg: 90, turn_rate_deg: 12}
