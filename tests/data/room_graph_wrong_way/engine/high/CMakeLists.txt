mpc_add_room(high DEPS low)
