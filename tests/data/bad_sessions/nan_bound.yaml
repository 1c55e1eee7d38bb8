# expect: controller.bounds.state_max[2] | expected a number or ±.inf, got .nan
version: 1
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 20
  Q: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [0.1]
  bounds:
    state_max: [.inf, 1, .nan, .inf]
