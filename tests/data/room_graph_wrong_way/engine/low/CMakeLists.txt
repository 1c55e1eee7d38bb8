mpc_add_room(low)
