# qp: the QP (P, q, A, l, u) and the solver interface, the MPC problem, the sparse QP builder
# and its stage layout, the condensed (inputs only) form.
mpc_add_room(qp DEPS model)
