# model.A comes from a CSV file with a NaN in it (tests/CMakeLists.txt: cli.user_model_nan_in_file).
model:
  kind: linear
  A: nan_A.csv
  B: [[0], [1]]
controller: {dt: 0.1, horizon: 10, Q: [1, 1], QN: [10, 10], R: [1]}
reference: {kind: constant}
simulation: {duration: 1, plant: linear}
