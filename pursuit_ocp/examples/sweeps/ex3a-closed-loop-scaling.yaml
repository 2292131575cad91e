name: ex3a-closed-loop-scaling
description: >-
  24 closed-loop missions (shrinking horizon, simulated unicycle, Neville intent) of paper
  Example 3(a): tracking weight x the moving obstacle's steering weight x velocity barrier.
  benchmarks/sweep_scaling.py runs it with 1 and 2 workers (speed-up, same metrics).
base: bases/ex3a-closed-loop-n50.yaml
grid:
  weights.w_d: [0.5, 1.0]
  obstacles.moving.w_b: [0.6, 1.2, 2.4]
  pursuer.v_max: [1.0, 1.2, 1.4, 1.6]
