version: 1
name: Differential drive to a goal
description: Unicycle from (0.1, 0.1) to (1.5, 1.5); nonlinear plant, 10 Hz MPC, N = 20.
model:
  name: diffdrive
controller:
  dt: 0.1
  horizon: 20
  Q: [10, 10, 0]
  QN: [100, 100, 0]
  R: [1, 1]
  bounds:
    input_min: [-0.5, -1.5]
    input_max: [0.5, 1.5]
  solver:
    name: active-set
reference:
  kind: constant
  base: [1.5, 1.5, 0]
estimator:
  kind: none
simulation:
  duration: 15
  plant: nonlinear
  initial_state: [0.1, 0.1, 0]
  seed: 1
