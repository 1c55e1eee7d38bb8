#pragma once
// Which variant of the solvers' small dense kernels this process runs.

namespace mpc {

/// "generic", "avx2" or "avx512": the widest variant the CPU and OS support, chosen once per
/// process on first use (or by this call), capped by the environment variable
/// MPCSTUDIO_KERNELS=generic|avx2|avx512|auto.
const char* dense_kernels_name();

}  // namespace mpc
