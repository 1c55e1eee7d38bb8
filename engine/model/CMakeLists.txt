# model: continuous and discrete linear models with outputs, ZOH/Euler/Tustin/FOH discretization,
# matrices from .mtx, .csv and .mat files (matio), model equations written as text (parsed and
# differentiated with GiNaC, evaluated on a tape), models a session writes (user_model.hpp), the
# Plant interface (nonlinear dynamics, linearization, inner loops), the model registry, ODE
# integrators.
mpc_add_room(model DEPS linalg PRIVATE_DEPS PkgConfig::GINAC PkgConfig::MATIO)
