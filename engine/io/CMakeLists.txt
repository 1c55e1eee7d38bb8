# io: exports of a tuned controller, Matrix Market QP sequences (read, write, record from a
# session), robot logs replayed through a session.
mpc_add_room(io DEPS session PRIVATE_DEPS nlohmann_json::nlohmann_json)
