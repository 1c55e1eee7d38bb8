# bench: benchmark drivers: QP sequence replays and test sets, the random MPC class, the
# estimator comparisons.
mpc_add_room(bench DEPS io)
