# The Tumbller sine session at N = 10 for 2000 s (200000 steps, several seconds): a run long
# enough to be stopped with Ctrl+C (SIGINT) by the interrupt test.
version: 1
name: Tumbller long run
description: The Tumbller sine session at N = 10 for 2000 s, long enough to stop with Ctrl+C.
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 10
  Q: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [0.1]
  bounds:
    state_min: [-.inf, -1, -1.5707963267948966, -.inf]
    state_max: [.inf, 1, 1.5707963267948966, .inf]
    input_min: [-1]
    input_max: [1]
  solver:
    name: admm
    # At eps 1e-4 the loop tracks like an exact solve (x RMSE 0.0109 m for both) since the
    # warm start is shifted one stage and free rows are dropped; before that, 1e-4 chattered.
    settings:
      eps_abs: 1.0e-4
      eps_rel: 1.0e-4
      max_iter: 4000
reference:
  kind: sine
  state: x
  amplitude: 0.3
  omega: 0.8
estimator:
  kind: none
simulation:
  duration: 2000
  plant: linear
  initial_state: [0, 0, 0, 0]
  seed: 1
