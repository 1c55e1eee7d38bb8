# control: the MPC controller (one step: update, solve, fallback), decoupled subsystems.
mpc_add_room(control DEPS solvers)
