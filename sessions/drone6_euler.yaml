# A point-mass drone as a linear model in discrete time by forward Euler, with gravity and a
# known wind carried by inputs that the bounds pin and the input reference fixes:
#   p' = v,   v' = [Fx; Fy; Fz] / m + [w; 0; -g],   m = 1 kg
# Inputs: thrust forces Fx, Fy, Fz [N], gravity g [m/s^2] (pinned at 9.81) and a wind
# acceleration w [m/s^2] along x (pinned at 0.5). At any steady hover Fz = m g = 9.81 N and
# Fx = -m w = -0.5 N, whatever the weights.
version: 1
name: Drone with gravity as an input (forward Euler)
description: 6 states, 5 inputs, forward Euler, N = 10, dt = 0.1; circles at 1 m radius.
model:
  kind: linear
  name: drone6
  time: continuous
  discretization: euler
  states:
    - {name: x, unit: m}
    - {name: y, unit: m}
    - {name: z, unit: m}
    - {name: vx, unit: m/s}
    - {name: vy, unit: m/s}
    - {name: vz, unit: m/s}
  inputs:
    - {name: Fx, unit: N}
    - {name: Fy, unit: N}
    - {name: Fz, unit: N}
    - {name: g, unit: m/s^2}
    - {name: w, unit: m/s^2}
  A:
    - [0, 0, 0, 1, 0, 0]
    - [0, 0, 0, 0, 1, 0]
    - [0, 0, 0, 0, 0, 1]
    - [0, 0, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0, 0]
  B:
    - [0, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0]
    - [0, 0, 0, 0, 0]
    - [1, 0, 0, 0, 1]
    - [0, 1, 0, 0, 0]
    - [0, 0, 1, -1, 0]
  operating_point:
    state: [0, 0, 1, 0, 0, 0]
    input: [-0.5, 0, 9.81, 9.81, 0.5]
controller:
  dt: 0.1
  horizon: 10
  Q: [10, 10, 10, 1, 1, 1]
  QN: [100, 100, 100, 10, 10, 10]
  R: [0.1, 0.1, 0.1, 1, 1]
  bounds:
    input_min: [-5, -5, 0, 9.81, 0.5]
    input_max: [5, 5, 20, 9.81, 0.5]
  solver:
    name: admm
reference:
  kind: circle
  states: [x, y, vx, vy]
  radius: 1
  period: 10
  base: [0, 0, 1, 0, 0, 0]
estimator:
  kind: none
simulation:
  duration: 20
  plant: linear
  initial_state: [1, 0, 1, 0, 0, 0]
  seed: 1
