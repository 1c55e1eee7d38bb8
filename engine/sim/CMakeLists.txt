# sim: what a closed-loop run is made of: the scenario, references, the estimator in the loop,
# the multi-rate simulator, the trace and its metrics.
mpc_add_room(sim DEPS control estimation PRIVATE_DEPS nlohmann_json::nlohmann_json)
