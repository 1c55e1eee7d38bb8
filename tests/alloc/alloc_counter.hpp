#pragma once
// Counts heap allocations in this test binary: alloc_main.cpp interposes malloc, calloc,
// realloc and the aligned variants (glibc), so operator new, std containers and Eigen's
// own allocator are all seen.
// Usage:  AllocationCounter c;  hot_path();  REQUIRE(c.count() == 0);
#include <cstddef>

namespace mpc::test {

std::size_t allocation_count();  ///< heap allocations since program start (this thread or not)

class AllocationCounter {
 public:
  AllocationCounter();
  std::size_t count() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace mpc::test
