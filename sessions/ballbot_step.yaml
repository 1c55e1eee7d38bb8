# Planar ballbot: 2 m step in ball position (paper sec. VII-C, Fig. 13). The MPC plans on the
# balancing-loop closed-loop model (eq. 20-21, ZOH at 100 Hz) and sends the loop its setpoints
# [theta, phi, theta_dot, phi_dot]; weights of eq. 46-48. Ball position = r theta, so the
# 2 m step is 2 / 0.0762 rad. The plant is the nonlinear model with the loop closed inside it.
version: 1
name: Ballbot step
description: Planar ballbot, 2 m step in ball position at t = 1 s; nonlinear plant, 100 Hz MPC, N = 50.
model:
  name: ballbot
controller:
  dt: 0.01
  horizon: 50
  Q: [100, 10, 10, 1]
  QN: [1000, 100, 100, 10]
  R: [1, 1, 1, 1]
  bounds:
    state_min: [-.inf, -0.3, -.inf, -.inf]
    state_max: [.inf, 0.3, .inf, .inf]
  solver:
    name: admm
    settings:
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
      max_iter: 4000
reference:
  kind: step
  state: theta
  size: 26.246719160104987
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 10
  plant: nonlinear
  seed: 1
