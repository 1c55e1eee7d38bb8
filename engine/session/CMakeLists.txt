# session: session files (YAML: parse, validate, write), the SQLite store of sessions,
# revisions and runs, and the scenario built from a session against the shipped models.
mpc_add_room(session DEPS sim models linalg PRIVATE_DEPS yaml-cpp SQLite::SQLite3)
