#pragma once
// Counts heap allocations of the whole test binary: allocation_counter_test.cpp replaces
// glibc's malloc family (forwarding to __libc_*), or under AddressSanitizer hooks into its
// allocator; Eigen, operator new and the standard containers all go through malloc. Read the
// count before and after a call.
#include <cstdint>

namespace needle::test {

std::uint64_t AllocationCount();

}  // namespace needle::test
