name: ex2a-weights
description: >-
  Paper Sec. 5.1, Fig. 3 on Example 2(a) (open loop): the three weights on a 4 x 3 x 4 grid
  around the scenario's w_d = 0.2, w_v = 1, w_b = 0.8. `pursuit-sweep --plot` draws each
  metric against each weight (averaged over the other two) and the RMSTE-CE Pareto front.
base: ../scenarios/ex2a-transverse.yaml
grid:
  weights.w_d: [0.05, 0.2, 0.8, 3.2]
  weights.w_v: [0.5, 1.0, 2.0]
  obstacles.crosser.w_b: [0.2, 0.4, 0.8, 1.6]
