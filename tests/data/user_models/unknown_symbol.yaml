# The equation for omega uses 'thta' (tests/CMakeLists.txt: cli.user_model_unknown_symbol).
model:
  kind: nonlinear
  states: [theta, omega]
  inputs: [tau]
  parameters: {g: 9.81, l: 0.5}
  dynamics:
    theta: "omega"
    omega: "-g/l*sin(thta) + tau"
controller: {dt: 0.01, horizon: 20, Q: [1, 1], QN: [10, 10], R: [1]}
reference: {kind: constant}
simulation: {duration: 1, plant: nonlinear}
