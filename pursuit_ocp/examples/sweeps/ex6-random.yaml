name: ex6-random
description: >-
  A random study on Example 6 (open loop): 100 draws of the three weights and the velocity
  barrier, uniform in the ranges (seeded, so the same 100 points every time). With --plot,
  the binned means give the Fig. 3 guideline and the Pareto front the best RMSTE-CE
  trade-offs that keep the 0.5 m margin.
base: ../scenarios/ex6-strategy-comparison.yaml
random:
  n: 100
  seed: 0
  ranges:
    weights.w_d: [0.05, 2.0]
    weights.w_v: [0.25, 4.0]
    obstacles.accelerating.w_b: [0.1, 3.0]
    pursuer.v_max: [1.6, 2.4]
