# expect: controller.R[0] | weights must be finite and >= 0, got -0.1
version: 1
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 20
  Q: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [-0.1]
