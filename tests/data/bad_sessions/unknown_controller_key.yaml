# expect: controller.Qx | unknown key; expected one of dt, horizon, Q, QN, R, bounds, solver
version: 1
model:
  name: tumbller
controller:
  dt: 0.01
  horizon: 20
  Qx: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [0.1]
