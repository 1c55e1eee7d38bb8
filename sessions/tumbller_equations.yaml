# The Tumbller of tumbller_sine.yaml written as equations instead of the compiled model
# (models/tumbller.cpp): a cart-pole with the pendulum's COM at (x + l sin(theta), l cos(theta)),
# J = I + m l^2, viscous friction b on the cart. Its linearization and its closed loop match the
# compiled robot's (tests/test_user_models.cpp).
version: 1
name: Tumbller written as equations
description: The Tumbller's cart-pole equations in the session; x = 0.3 sin(0.8 t), 100 Hz, N = 20.
model:
  kind: nonlinear
  name: tumbller_equations
  discretization: zoh
  states:
    - {name: x, unit: m}
    - {name: x_dot, unit: m/s}
    - {name: theta, unit: rad}
    - {name: theta_dot, unit: rad/s}
  inputs:
    - {name: F, unit: N}
  parameters:
    M: {value: 0.493, unit: kg, description: cart (wheel base) mass}
    m: {value: 0.312, unit: kg, description: pendulum (body) mass}
    I: {value: 0.00024, unit: kg m^2, description: body inertia about its COM}
    l: {value: 0.04, unit: m, description: axle to body COM}
    b: {value: 0.01, unit: N s/m, description: viscous friction on the cart}
    g: {value: 9.81, unit: m/s^2}
    R_r: {value: 4, unit: ohm, description: motor armature resistance}
    k_T: {value: 7.5, unit: N/A, description: motor force constant at the wheel rim}
  dynamics:
    x: "x_dot"
    x_dot: "((I + m*l^2)*(F - b*x_dot + m*l*sin(theta)*theta_dot^2) - m*l*cos(theta)*m*l*g*sin(theta)) / ((M + m)*(I + m*l^2) - (m*l*cos(theta))^2)"
    theta: "theta_dot"
    theta_dot: "((M + m)*m*l*g*sin(theta) - m*l*cos(theta)*(F - b*x_dot + m*l*sin(theta)*theta_dot^2)) / ((M + m)*(I + m*l^2) - (m*l*cos(theta))^2)"
  outputs:
    - {name: motor_voltage, unit: V, equation: "R_r/(2*k_T)*F"}
controller:
  dt: 0.01
  horizon: 20
  Q: [1000, 0.1, 3, 0.1]
  QN: [10000, 1, 30, 1]
  R: [0.1]
  bounds:
    state_min: [-.inf, -1, -1.5707963267948966, -.inf]
    state_max: [.inf, 1, 1.5707963267948966, .inf]
    input_min: [-1]
    input_max: [1]
  solver:
    name: admm
    settings:
      eps_abs: 1.0e-4
      eps_rel: 1.0e-4
      max_iter: 4000
reference:
  kind: sine
  state: x
  amplitude: 0.3
  omega: 0.8
estimator:
  kind: none
simulation:
  duration: 10
  plant: nonlinear
  initial_state: [0, 0, 0, 0]
  seed: 1
