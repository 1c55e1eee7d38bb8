# The DC motor servo of dc_motor_servo.yaml with its matrices read from a MATLAB/Octave .mat file.
# J = 0.01 kg m^2 rotor inertia, b = 0.1 N m s viscous friction, K = 0.01 N m/A (= V s/rad)
# torque and back-EMF constant, R = 1 ohm, L = 0.5 H:
#   d/dt [theta; omega; i] = [0 1 0; 0 -b/J K/J; 0 -K/L -R/L] [theta; omega; i] + [0; 0; 1/L] V
# With |V| <= 12 V the speed can never exceed K 12 / (b R + K^2) = 1.1988 rad/s (both poles are
# real, so the step response does not overshoot): a 1 rad move takes at least 0.83 s.
version: 1
name: DC motor position servo (.mat)
description: Continuous state-space DC motor (matrices from a .mat file, ZOH) moving its shaft by 1 rad.
model:
  kind: linear
  name: dc_motor
  time: continuous
  discretization: zoh
  # A, B, C, D as Octave/MATLAB wrote them: save -v6 dc_motor.mat A B C D
  file: models/dc_motor.mat
  states:
    - {name: theta, unit: rad}
    - {name: omega, unit: rad/s}
    - {name: current, unit: A}
  inputs:
    - {name: voltage, unit: V}
  outputs:
    - {name: shaft_angle, unit: rad}
controller:
  dt: 0.02
  horizon: 30
  Q: [100, 1, 0.01]
  QN: [1000, 10, 0.1]
  R: [0.001]
  bounds:
    input_min: [-12]
    input_max: [12]
  solver:
    name: riccati
reference:
  kind: step
  state: theta
  size: 1
  time: 0.5
estimator:
  kind: none
simulation:
  duration: 6
  plant: nonlinear
  initial_state: [0, 0, 0]
  seed: 1
