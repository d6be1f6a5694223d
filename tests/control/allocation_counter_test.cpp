// Replacement of the malloc family (glibc manual, "Replacing malloc": malloc, free, calloc
// and realloc, plus the aligned variants), counting every allocation; under AddressSanitizer
// the sanitizer allocator's hooks count instead. The counter is a process-wide atomic:
// test-only state, never used by the library.
#include "control/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
#define NEEDLE_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NEEDLE_UNDER_ASAN 1
#endif
#endif

namespace {
std::atomic<std::uint64_t> g_allocations{0};
}

#if defined(NEEDLE_UNDER_ASAN)
// Under AddressSanitizer malloc is the sanitizer's and must stay so (a replacement would hand
// it memory it did not allocate): its allocator calls these hooks on every allocation.
#include <sanitizer/allocator_interface.h>
namespace {
void OnMalloc(const volatile void*, std::size_t) { g_allocations.fetch_add(1, std::memory_order_relaxed); }
void OnFree(const volatile void*) {}
[[maybe_unused]] const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);
}

extern "C" {
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  void* pointer = __libc_memalign(alignment, size);
  if (pointer == nullptr) return ENOMEM;
  *out = pointer;
  return 0;
}
void free(void* pointer) { __libc_free(pointer); }
}
#endif

namespace needle::test {
std::uint64_t AllocationCount() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace needle::test

namespace needle {
namespace {

// The counter must see what the zero-allocation tests claim is absent.
TEST(AllocationCounterTest, SeesContainerEigenAndNewAllocations) {
  const std::uint64_t before = test::AllocationCount();
  std::vector<double> v(100, 1.0);
  const std::uint64_t after_vector = test::AllocationCount();
  Eigen::VectorXd e = Eigen::VectorXd::Ones(100);
  const std::uint64_t after_eigen = test::AllocationCount();
  auto* p = new int(3);
  const std::uint64_t after_new = test::AllocationCount();
  delete p;
  EXPECT_GT(after_vector, before);
  EXPECT_GT(after_eigen, after_vector);
  EXPECT_GT(after_new, after_eigen);
  EXPECT_DOUBLE_EQ(v[0] + e(0), 2.0);
}

}  // namespace
}  // namespace needle
