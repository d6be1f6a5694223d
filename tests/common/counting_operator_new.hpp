#pragma once
// Test-only instrumentation: replaces every replaceable global operator new and delete
// (plain, array, nothrow, aligned, sized) with versions that count the allocations and
// forward to malloc / aligned_alloc and free. All of them, so that memory from any new is
// released by a matching delete: replacing only some mixes the C++ runtime's own operators
// with these, which AddressSanitizer reports as alloc-dealloc mismatches. malloc itself is
// left alone, so the sanitizers' allocator stays in charge.
//
// Include this header in exactly one source file of a test executable (the replacements are
// definitions). Read OperatorNewCount() before and after the code under test.
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace needle::test {
inline std::atomic<std::uint64_t> operator_new_count{0};
inline std::uint64_t OperatorNewCount() { return operator_new_count.load(std::memory_order_relaxed); }

inline void* CountedAllocate(std::size_t size, std::size_t alignment) {
  operator_new_count.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  if (alignment <= alignof(std::max_align_t)) return std::malloc(size);
  // aligned_alloc wants a size that is a multiple of the alignment.
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}
inline void* CountedNew(std::size_t size, std::size_t alignment = 0) {
  if (void* p = CountedAllocate(size, alignment)) return p;
  throw std::bad_alloc();
}
}  // namespace needle::test

void* operator new(std::size_t size) { return needle::test::CountedNew(size); }
void* operator new[](std::size_t size) { return needle::test::CountedNew(size); }
void* operator new(std::size_t size, std::align_val_t a) {
  return needle::test::CountedNew(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return needle::test::CountedNew(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return needle::test::CountedAllocate(size, 0);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return needle::test::CountedAllocate(size, 0);
}
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return needle::test::CountedAllocate(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return needle::test::CountedAllocate(size, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
