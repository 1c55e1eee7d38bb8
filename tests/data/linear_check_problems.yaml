# A linear model with what `check` warns about: a fast mode that no input reaches (T' = -50 T,
# dt |lambda| = 1 at dt = 0.02 s), and a step reference on p to 2 m past its bound of 1.5 m.
version: 1
name: Check findings
model:
  kind: linear
  name: cart_with_heater
  time: continuous
  states:
    - {name: p, unit: m}
    - {name: v, unit: m/s}
    - {name: T, unit: K}
  inputs:
    - {name: F, unit: N}
  A:
    - [0, 1, 0]
    - [0, -0.5, 0]
    - [0, 0, -50]
  B:
    - [0]
    - [2]
    - [0]
controller:
  dt: 0.02
  horizon: 30
  Q: [10, 1, 0]
  QN: [100, 10, 0]
  R: [0.1]
  bounds:
    state_min: [-1.5, -2, -.inf]
    state_max: [1.5, 2, .inf]
    input_min: [-5]
    input_max: [5]
  solver: {name: ipm}
reference: {kind: step, state: p, size: 2, time: 1}
estimator: {kind: none}
simulation: {duration: 4, plant: linear, initial_state: [0, 0, 0], seed: 1}
