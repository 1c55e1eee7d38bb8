# expect: <file> | YAML syntax error at line 7, column 10
version: 1
model:
  name: tumbller
controller:
  dt: [0.01
  horizon: 20
