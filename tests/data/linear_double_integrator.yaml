# A double integrator written as inline matrices (model.kind linear): p' = v, v' = u. The plans
# tests read its predicted trajectories back and check them against the model's recursion.
version: 1
name: Double integrator step
model:
  kind: linear
  name: double_integrator
  time: continuous
  states:
    - {name: p, unit: m}
    - {name: v, unit: m/s}
  inputs:
    - {name: u, unit: m/s^2}
  A:
    - [0, 1]
    - [0, 0]
  B:
    - [0]
    - [1]
controller:
  dt: 0.05
  horizon: 20
  Q: [10, 1]
  QN: [100, 10]
  R: [0.1]
  bounds:
    state_min: [-.inf, -1]
    state_max: [.inf, 1]
    input_min: [-2]
    input_max: [2]
  solver: {name: ipm}
reference: {kind: step, state: p, size: 1, time: 0.5}
estimator: {kind: none}
simulation: {duration: 10, plant: linear, initial_state: [0, 0], seed: 1}
