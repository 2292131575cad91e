name: ex3b-table3
description: >-
  Paper Table III (Example 3(b), open loop): the seven configurations of the velocity barrier
  and the two steering weights, as explicit cases on configuration 1's scenario
  (w_d = w_v = 1). Compare the CSV with the table: RMSTE, CE, MSM-1, MSM-2, PV.
base: ../scenarios/ex3b-config1.yaml
cases:
  - {pursuer.v_max: 1.2, obstacles.obstacle-1.w_b: 2.0, obstacles.obstacle-2.w_b: 0.2}
  - {pursuer.v_max: 1.2, obstacles.obstacle-1.w_b: 0.2, obstacles.obstacle-2.w_b: 2.0}
  - {pursuer.v_max: 1.8, obstacles.obstacle-1.w_b: 0.2, obstacles.obstacle-2.w_b: 2.0}
  - {pursuer.v_max: 1.8, obstacles.obstacle-1.w_b: 1.0, obstacles.obstacle-2.w_b: 1.0}
  - {pursuer.v_max: 1.2, obstacles.obstacle-1.w_b: 1.0, obstacles.obstacle-2.w_b: 1.0}
  - {pursuer.v_max: 0.8, obstacles.obstacle-1.w_b: 1.0, obstacles.obstacle-2.w_b: 1.0}
  - {pursuer.v_max: 1.2, obstacles.obstacle-1.w_b: 0.2, obstacles.obstacle-2.w_b: 0.2}
