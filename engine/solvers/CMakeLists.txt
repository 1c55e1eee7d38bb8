# solvers: the in-house QP solvers (ADMM, interior point, Riccati interior point, active set),
# their scaling and stage-wise KKT helpers, and the factory that makes one from its settings.
mpc_add_room(solvers DEPS qp)
