# Quadrotor horizontal sawtooth (paper Fig. 9): y ramps from -0.75 to 0.75 m in 4 s and jumps back,
# a reference no vehicle can follow at the jump; the preview starts the return early.
version: 1
name: Drone horizontal sawtooth
description: 5 kg quadrotor tracks a sawtooth in y (0.75 m amplitude, 4 s period) with instant jumps back; nonlinear plant, 50 Hz MPC, N = 20.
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
    name: ipm
reference:
  kind: sawtooth
  state: y
  amplitude: 0.75
  period: 4.0
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 15
  plant: nonlinear
  seed: 1
