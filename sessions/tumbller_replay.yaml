# Tumbller sine tracking with state estimation from the IMU and the wheel encoders, for replaying
# sessions/logs/tumbller_imu.csv (see sessions/logs/README.md for how that log was made):
#   mpcstudio-headless replay-log sessions/logs/tumbller_imu.csv --session sessions/tumbller_replay.yaml
# Controller as in tumbller_sine.yaml. The estimator is a Kalman filter on the MPC model that measures
# x (wheel encoder), theta (accelerometer tilt atan2(ax_raw, az_raw)) and theta_dot (gyro), already in
# state units in the log; the raw counts are logged beside them. A chi-square gate on the innovation
# drops the I2C-corrupted samples (raw a_z at 0 and below makes the tilt jump by more than pi/2).
version: 1
name: Tumbller replay (IMU + encoders)
description: Sine tracking on the nonlinear Tumbller with a Kalman filter on encoder, accelerometer and gyro.
model:
  name: tumbller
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
      eps_abs: 1.0e-5
      eps_rel: 1.0e-5
      max_iter: 4000
reference:
  kind: sine
  state: x
  amplitude: 0.3
  omega: 0.8
estimator:
  kind: kf
  measured: [x, theta, theta_dot]
  # encoder quantization (0.27 mm steps), accelerometer tilt (120 counts of 17500 per g), gyro
  measurement_noise: [0.0005, 0.008, 0.012]
  # per control period: unmodelled force noise (0.02 N) and the linear model's mismatch
  process_noise: [1.0e-5, 1.0e-3, 1.0e-4, 1.0e-2]
  initial_std: [0.01, 0.05, 0.02, 0.05]
  gate_probability: 0.999999
  log:
    time: t
    measurement: [x_enc, theta_acc, gyro]
    input: [u]
simulation:
  duration: 10
  plant: nonlinear
  initial_state: [0, 0, 0, 0]
  seed: 1
