# estimation: Kalman filters (linear, steady state, tilt, extended), the complementary filter,
# moving horizon estimation, the innovation gate.
mpc_add_room(estimation DEPS solvers)
