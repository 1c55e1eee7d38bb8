# Quadrotor out-and-back (paper Fig. 8): a straight leg at 1 m/s that starts and reverses
# instantly (not dynamically feasible: the MPC's preview rounds the corners off).
version: 1
name: Drone out and back
description: 5 kg quadrotor flies 3 m out along x at 1 m/s, waits 2 s, flies back; nonlinear plant, 50 Hz MPC, N = 20.
model:
  name: quadrotor
controller:
  dt: 0.02
  horizon: 20
  Q: [20, 20, 100, 5, 5, 10, 1, 1]
  QN: [200, 200, 1000, 50, 50, 100, 10, 10]
  R: [10, 10, 0.2]
  bounds:
    state_min: [-.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -0.3490658503988659, -0.3490658503988659]
    state_max: [.inf, .inf, .inf, .inf, .inf, .inf, 0.3490658503988659, 0.3490658503988659]
    input_min: [-0.3490658503988659, -0.3490658503988659, 1.962]
    input_max: [0.3490658503988659, 0.3490658503988659, 14.715]
  solver:
    name: active-set
reference:
  kind: out_and_back
  states: [x, y, vx, vy]
  distance: 3.0
  speed: 1.0
  dwell: 2.0
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 12
  plant: nonlinear
  seed: 1
