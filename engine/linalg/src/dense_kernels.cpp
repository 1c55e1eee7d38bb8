// The dense kernels' variants (dense_kernels.inc, once per instruction set) and the choice of
// one at run time (see dense_mv.hpp).
//
// Each variant lives in its own namespace inside an unnamed one, so nothing of it has external
// linkage and no two variants (nor a variant and generic code elsewhere) can be merged by the
// linker. The wide variants are compiled inside a target region that starts after every
// header: the standard library's and Eigen's inline code stays compiled for the build's own
// target (what a wide kernel inlines from it is compiled into that kernel only), and the only
// code with the wide instruction sets is the kernels' own, on raw double pointers.
// GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 intrinsic headers: the
// deliberately self-initialised _mm256_undefined_pd() behind _mm512_extractf64x4_pd and
// _mm512_castpd512_pd256 (a false positive, GCC bug 105593, fixed in GCC 13). It is reported
// where those intrinsics are inlined, so it can only be switched off for the whole file.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// Without AVX, GCC notes that the generic variant's four-double vectors are passed and returned
// in memory (-Wpsabi, "AVX vector return without AVX enabled changes the ABI"): every function
// here but the tables' accessors has internal linkage, so no call crosses an ABI boundary.
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>

#include "mpc/common/log.hpp"
#include "mpc/linalg/dense_mv.hpp"
#include "mpc/linalg/kernels.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#define MPC_DENSE_X86 1
#else
#define MPC_DENSE_X86 0
#endif

namespace mpc::detail {
namespace {

namespace generic {
#define MPC_DENSE_AVX512 0
#include "dense_kernels.inc"
#undef MPC_DENSE_AVX512
constexpr DenseKernels kTable = table("generic");
}  // namespace generic

#if MPC_DENSE_X86
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#endif
namespace avx2 {
#define MPC_DENSE_AVX512 0
#include "dense_kernels.inc"
#undef MPC_DENSE_AVX512
constexpr DenseKernels kTable = table("avx2");
}  // namespace avx2
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx512f,avx512vl,avx512dq,avx512bw,avx2,fma"))), \
                             apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")
#endif
namespace avx512 {
#define MPC_DENSE_AVX512 1
#include "dense_kernels.inc"
#undef MPC_DENSE_AVX512
constexpr DenseKernels kTable = table("avx512");
}  // namespace avx512
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif

/// XCR0 (which register states the OS saves), 0 without OSXSAVE.
unsigned long long xcr0() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE)) return 0;
  unsigned lo = 0, hi = 0;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<unsigned long long>(hi) << 32) | lo;
}

bool cpu_runs_avx2() {
  __builtin_cpu_init();
  const bool os = (xcr0() & 0x6) == 0x6;  // SSE and AVX state
  return os && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

bool cpu_runs_avx512() {
  __builtin_cpu_init();
  const bool os = (xcr0() & 0xE6) == 0xE6;  // also the opmask and all 32 ZMM registers' state
  return os && cpu_runs_avx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
}
#endif  // MPC_DENSE_X86

struct Variants {
  const DenseKernels* list[3] = {};
  std::size_t count = 0;
};

const Variants& variants() {
  static const Variants v = [] {
    Variants r;
    r.list[r.count++] = &generic::kTable;
#if MPC_DENSE_X86
    if (cpu_runs_avx2()) r.list[r.count++] = &avx2::kTable;
    if (cpu_runs_avx512()) r.list[r.count++] = &avx512::kTable;
#endif
    return r;
  }();
  return v;
}

/// Width rank of a variant name (0 generic, 1 avx2, 2 avx512); -1: unknown.
int rank_of(const char* name) {
  if (std::strcmp(name, "generic") == 0) return 0;
  if (std::strcmp(name, "avx2") == 0) return 1;
  if (std::strcmp(name, "avx512") == 0) return 2;
  return -1;
}

}  // namespace

constinit std::atomic<const DenseKernels*> g_dense_kernels{nullptr};

std::span<const DenseKernels* const> dense_kernel_variants() {
  const Variants& v = variants();
  return {v.list, v.count};
}

const DenseKernels* dense_kernels_for(const char* request) {
  const auto all = dense_kernel_variants();
  if (request == nullptr || request[0] == '\0' || std::strcmp(request, "auto") == 0) return all.back();
  const int cap = rank_of(request);
  if (cap < 0) return nullptr;
  const DenseKernels* best = all.front();
  for (const DenseKernels* k : all) {
    if (rank_of(k->name) <= cap) best = k;
  }
  return best;
}

const DenseKernels& choose_dense_kernels() noexcept {
  const char* request = std::getenv("MPCSTUDIO_KERNELS");
  const DenseKernels* k = dense_kernels_for(request);
  if (k == nullptr) {
    k = dense_kernels_for(nullptr);
    try {
      log_warning(std::string("MPCSTUDIO_KERNELS=") + request +
                  " is not one of generic, avx2, avx512, auto: using the widest kernels (" + k->name + ")");
    } catch (...) {  // no warning then; the kernels still run
    }
  }
  // Threads that get here at the same time choose the same variant; the first one stores it.
  const DenseKernels* expected = nullptr;
  if (!g_dense_kernels.compare_exchange_strong(expected, k, std::memory_order_relaxed)) return *expected;
  return *k;
}

}  // namespace mpc::detail

namespace mpc {

const char* dense_kernels_name() { return detail::dense_kernels().name; }

}  // namespace mpc
