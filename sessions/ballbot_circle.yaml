# 3D ballbot on a 1 m circle (paper sec. VII-C, Fig. 14): the sagittal and frontal planes are
# decoupled, so the controller runs one planar MPC per plane (controller.decoupled: two QPs per
# control step), each with the planar session's weights (eq. 46-48) and N = 200 (see
# ballbot_ramp.yaml for why the horizon is that long). The circle drives the ball angles
# theta_x, theta_y and their rates: radius 1 m / r = 13.12 rad, one turn in 12 s. The robot
# starts at the circle's centre; the path from there onto the circle is not in the reference.
version: 1
name: Ballbot circle (3D)
description: 3D ballbot (two planar MPCs) on a 1 m circle, 12 s per turn, from the centre; nonlinear plant with the 500 Hz balancing loops.
model:
  name: ballbot3d
controller:
  dt: 0.01
  horizon: 200
  Q: [100, 10, 10, 1, 100, 10, 10, 1]
  QN: [1000, 100, 100, 10, 1000, 100, 100, 10]
  R: [1, 1, 1, 1, 1, 1, 1, 1]
  bounds:
    state_min: [-.inf, -0.3, -.inf, -.inf, -.inf, -0.3, -.inf, -.inf]
    state_max: [.inf, 0.3, .inf, .inf, .inf, 0.3, .inf, .inf]
  solver:
    name: active-set
  decoupled: true
reference:
  kind: circle
  states: [theta_x, theta_y, theta_dot_x, theta_dot_y]
  radius: 13.123359580052494
  period: 12.0
  center_x: 0.0
  center_y: 0.0
  phase: 0.0
  time: 0.0
estimator:
  kind: none
simulation:
  duration: 15
  plant: nonlinear
  seed: 1
