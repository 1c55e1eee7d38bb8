# Quadrotor racetrack: one lap of a 6 m x 3 m stadium (two 3 m straights, two semicircles of
# 3 m diameter; 15.4 m) at 1.5 m/s, then the reference stops dead at the start point.
version: 1
name: Drone racetrack
description: 5 kg quadrotor laps a 6 m x 3 m stadium track at 1.5 m/s and stops abruptly at the end; nonlinear plant, 50 Hz MPC, N = 20.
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
    name: admm
    settings:
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
reference:
  kind: racetrack
  states: [x, y, vx, vy]
  speed: 1.5
  laps: 1
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 15
  plant: nonlinear
  seed: 1
