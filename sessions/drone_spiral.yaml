# Quadrotor rising spiral (paper sec. VII-B, Fig. 7): weights eq. 43-45 (DESIGN.md sec. 4), MPC at
# 50 Hz with N = 20. The spiral starts at the drone's position (centre at x = -1) and drives x, y, z
# and their velocities. Plant: the nonlinear model with its inner attitude PD loop.
version: 1
name: Drone rising spiral
description: 5 kg quadrotor on a rising spiral (1 m radius, 8 s per turn, climbing 0.1 m/s); nonlinear plant with the attitude loop, 50 Hz MPC, N = 20.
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
    name: riccati
reference:
  kind: spiral
  states: [x, y, z, vx, vy, vz]
  radius: 1.0
  period: 8.0
  climb_rate: 0.1
  center_x: -1.0
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 20
  plant: nonlinear
  seed: 1
