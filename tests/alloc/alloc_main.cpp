// Test binary that counts every heap allocation, so a test can prove a hot path allocates
// nothing after setup. glibc lets an executable interpose malloc and friends; the real
// allocator stays reachable as __libc_malloc etc.
#define CATCH_CONFIG_MAIN
#include <Eigen/Dense>
#include <atomic>
#include <catch2/catch.hpp>
#include <cerrno>
#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
std::atomic<std::size_t> g_allocations{0};
inline void count_one() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count_one();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count_one();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t al, std::size_t n) {
  count_one();
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  count_one();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  count_one();
  void* p = __libc_memalign(al, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}

namespace mpc::test {
std::size_t allocation_count() { return g_allocations.load(std::memory_order_relaxed); }
AllocationCounter::AllocationCounter() : start_(allocation_count()) {}
}  // namespace mpc::test

TEST_CASE("allocation counter sees operator new, std::vector and Eigen", "[alloc]") {
  mpc::test::AllocationCounter c;
  int* p = new int(3);
  CHECK(c.count() == 1);
  delete p;
  std::vector<double> v(100);
  CHECK(c.count() == 2);
  Eigen::VectorXd e(64);
  CHECK(c.count() == 3);
  (void)v;
  (void)e;
}
