#pragma once
namespace mpc {
inline int high() { return 1; }
}  // namespace mpc
