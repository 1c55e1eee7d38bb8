# A planar two-link arm in a vertical plane written as equations: joint angles q1 (shoulder,
# from the horizontal) and q2 (elbow, relative to link 1), joint torques tau1, tau2.
#   M(q) q'' + c(q, q') + G(q) + b q' = tau
#   M11 = I1 + I2 + m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2)
#   M12 = I2 + m2 (lc2^2 + l1 lc2 cos q2),  M22 = I2 + m2 lc2^2,  h = m2 l1 lc2 sin q2
#   c = [-h (2 q1' q2' + q2'^2); h q1'^2]
#   G = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2); m2 lc2 g cos(q1 + q2)]
# q'' = M^-1 (tau - c - G - b q') written out with det = M11 M22 - M12^2. The torques that hold
# the arm at rest are solved for (trim) at the operating pose; at any rest pose tau = G(q).
version: 1
name: Two-link arm written as equations
description: Planar 2-link arm under gravity; holds a pose found by trim, then moves the shoulder by 0.3 rad.
model:
  kind: nonlinear
  name: arm2
  discretization: zoh
  states:
    - {name: q1, unit: rad}
    - {name: q2, unit: rad}
    - {name: q1_dot, unit: rad/s}
    - {name: q2_dot, unit: rad/s}
  inputs:
    - {name: tau1, unit: N m}
    - {name: tau2, unit: N m}
  parameters:
    m1: {value: 1.0, unit: kg}
    m2: {value: 0.8, unit: kg}
    l1: {value: 0.5, unit: m, description: length of link 1}
    lc1: {value: 0.25, unit: m, description: shoulder to the COM of link 1}
    lc2: {value: 0.2, unit: m, description: elbow to the COM of link 2}
    I1: {value: 0.02, unit: kg m^2, description: inertia of link 1 about its COM}
    I2: {value: 0.01, unit: kg m^2, description: inertia of link 2 about its COM}
    b: {value: 0.05, unit: N m s/rad, description: viscous joint friction}
    g: {value: 9.81, unit: m/s^2}
  dynamics:
    q1: "q1_dot"
    q2: "q2_dot"
    q1_dot: "((I2 + m2*lc2^2)*(tau1 + m2*l1*lc2*sin(q2)*(2*q1_dot*q2_dot + q2_dot^2) - (m1*lc1 + m2*l1)*g*cos(q1) - m2*lc2*g*cos(q1 + q2) - b*q1_dot) - (I2 + m2*(lc2^2 + l1*lc2*cos(q2)))*(tau2 - m2*l1*lc2*sin(q2)*q1_dot^2 - m2*lc2*g*cos(q1 + q2) - b*q2_dot)) / ((I1 + I2 + m1*lc1^2 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(q2)))*(I2 + m2*lc2^2) - (I2 + m2*(lc2^2 + l1*lc2*cos(q2)))^2)"
    q2_dot: "((I1 + I2 + m1*lc1^2 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(q2)))*(tau2 - m2*l1*lc2*sin(q2)*q1_dot^2 - m2*lc2*g*cos(q1 + q2) - b*q2_dot) - (I2 + m2*(lc2^2 + l1*lc2*cos(q2)))*(tau1 + m2*l1*lc2*sin(q2)*(2*q1_dot*q2_dot + q2_dot^2) - (m1*lc1 + m2*l1)*g*cos(q1) - m2*lc2*g*cos(q1 + q2) - b*q1_dot)) / ((I1 + I2 + m1*lc1^2 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(q2)))*(I2 + m2*lc2^2) - (I2 + m2*(lc2^2 + l1*lc2*cos(q2)))^2)"
  operating_point:
    state: [0.5, 0.8, 0, 0]
    trim:
      inputs: [tau1, tau2]
      states: [q1_dot, q2_dot]
controller:
  dt: 0.01
  horizon: 30
  Q: [200, 200, 1, 1]
  QN: [2000, 2000, 10, 10]
  R: [0.1, 0.1]
  bounds:
    input_min: [-15, -8]
    input_max: [15, 8]
  solver:
    name: riccati
reference:
  kind: step
  state: q1
  time: 0.5
  size: 0.3
  base: [0.5, 0.8, 0, 0]
estimator:
  kind: none
simulation:
  duration: 5
  plant: nonlinear
  initial_state: [0.5, 0.8, 0, 0]
  seed: 1
