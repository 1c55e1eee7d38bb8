# model: continuous and discrete linear models, ZOH/Euler discretization, the Plant interface
# (nonlinear dynamics, linearization, inner loops), the model registry, ODE integrators, and
# model equations written as text (parsed and differentiated with GiNaC, evaluated on a tape).
mpc_add_room(model DEPS linalg PRIVATE_DEPS PkgConfig::GINAC PkgConfig::MATIO)
