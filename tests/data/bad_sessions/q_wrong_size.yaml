# expect: controller.Q | expected 4 entries (one per state: x, x_dot, theta, theta_dot) or a 4x4 matrix, got 3
version: 1
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 20
  Q: [1000, 0.1, 3]
  QN: [10000, 1, 30, 1]
  R: [0.1]
