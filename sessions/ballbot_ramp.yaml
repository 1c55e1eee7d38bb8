# Planar ballbot: ball position ramp at 0.1 m/s (paper sec. VII-C, Fig. 12, and the hardware
# run of sec. VIII-B). The MPC plans on the balancing-loop closed-loop model (eq. 20-21, ZOH at
# 100 Hz) and sends the loop its setpoints [theta, phi, theta_dot, phi_dot]; weights of
# eq. 46-48. Ball position = r theta, so the slope is 0.1 / 0.0762 rad/s. Only theta is
# referenced (theta_dot's reference stays 0: the reference need not be dynamically feasible).
# Horizon. With these weights the unconstrained receding-horizon loop is unstable up to N = 150
# (spectral radius 1.031 for N = 20 and 50, for every balancing-loop gain tried): the input
# cost R on the setpoints is cheap next to Q (the loop gain |K| ~ 120 makes torque nearly free),
# so a short-horizon plan pins theta_dot and leaves the lean on the zero dynamics of that
# channel, phi'' = 9.4 phi (+3.07 /s). N = 200 (2 s, about the length of the manoeuvre) gives
# radius 0.977 (N = 150: 1.014, N = 170: 0.996).
# Solver: active-set (exact, warm-started; the Riccati IPM stalls at max_iter on the
# larger steps of this model).
version: 1
name: Ballbot ramp
description: Planar ballbot, ball position ramp 0.1 m/s from t = 1 s; nonlinear plant, 100 Hz MPC, N = 200.
model:
  name: ballbot
controller:
  dt: 0.01
  horizon: 200
  Q: [100, 10, 10, 1]
  QN: [1000, 100, 100, 10]
  R: [1, 1, 1, 1]
  bounds:
    state_min: [-.inf, -0.3, -.inf, -.inf]
    state_max: [.inf, 0.3, .inf, .inf]
  solver:
    name: active-set
reference:
  kind: ramp
  state: theta
  slope: 1.3123359580052494
  time: 1.0
estimator:
  kind: none
simulation:
  duration: 10
  plant: nonlinear
  seed: 1
