# Quadrotor 1 m step in x, then 0.5 m up in z (DESIGN.md §4: weights of the authors' drone
# simulation). MPC at 25 Hz with N = 20 on the ZOH-discretized hover model; the plant is the
# nonlinear model (rotation of the thrust vector).
version: 1
name: Drone step
description: 5 kg quadrotor, step of 1 m in x at t = 1 s; nonlinear plant, 25 Hz MPC, N = 20.
model:
  name: quadrotor
controller:
  dt: 0.04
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
    name: admm
    settings:
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
reference:
  kind: step
  state: x
  size: 1.0
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 10
  plant: nonlinear
  seed: 1
