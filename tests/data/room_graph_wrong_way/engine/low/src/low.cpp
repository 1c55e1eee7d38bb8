// A low room reaching up: the edge room-graph must refuse.
#include "mpc/high/high.hpp"
int low() { return mpc::high(); }
