# model.A has 2 rows of 3: not square (tests/CMakeLists.txt: cli.user_model_nonsquare_A).
model:
  kind: linear
  A: [[0, 1, 0], [0, 0, 1]]
  B: [[0], [1]]
controller: {dt: 0.1, horizon: 10, Q: [1, 1], QN: [10, 10], R: [1]}
reference: {kind: constant}
simulation: {duration: 1, plant: linear}
