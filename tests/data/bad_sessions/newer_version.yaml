# expect: version | unsupported session version 2 (this build reads 1); upgrade MPC Studio
version: 2
model:
  name: tumbller
  variant: v2-only-key
