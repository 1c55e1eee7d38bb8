# linalg: sparse LDLᵀ (AMD ordering, supernodes), the small dense kernels the solvers run on,
# and the Riccati equations (DARE, CARE) every other room takes its LQR and filter gains from.
mpc_add_room(linalg DEPS common)
