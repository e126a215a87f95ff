// Counts heap allocations of the whole test executable: operator new and malloc/calloc/realloc
// (through glibc's __libc_* entry points; Eigen allocates with malloc). Include it in exactly one
// translation unit of an executable. Under AddressSanitizer nothing is replaced (sanitizers.h
// says why) and the counting tests skip themselves.
#pragma once

#include <atomic>
#include <cstddef>
#include <new>

#include "sanitizers.h"

namespace ikinqp::testing {

inline std::atomic<long> allocations{0};
inline std::atomic<bool> counting{false};

inline void note_allocation() noexcept {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
}

// Allocations made while it lives.
class AllocationScope {
 public:
  AllocationScope() noexcept {
    allocations = 0;
    counting = true;
  }
  ~AllocationScope() { counting = false; }
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  long count() const noexcept { return allocations.load(); }
};

}  // namespace ikinqp::testing

#if !IKINQP_TEST_ASAN
extern "C" {
void* __libc_malloc(std::size_t size);                     // NOLINT(bugprone-reserved-identifier)
void* __libc_calloc(std::size_t count, std::size_t size);  // NOLINT(bugprone-reserved-identifier)
void* __libc_realloc(void* ptr, std::size_t size);         // NOLINT(bugprone-reserved-identifier)
void __libc_free(void* ptr);                               // NOLINT(bugprone-reserved-identifier)
void* malloc(std::size_t size) {
  ikinqp::testing::note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  ikinqp::testing::note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) {
  ikinqp::testing::note_allocation();
  return __libc_realloc(ptr, size);
}
}

void* operator new(std::size_t size) {
  ikinqp::testing::note_allocation();
  void* ptr = __libc_malloc(size == 0 ? 1 : size);
  if (ptr == nullptr) throw std::bad_alloc();
  return ptr;
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* ptr) noexcept {
  __libc_free(ptr);
}
void operator delete[](void* ptr) noexcept {
  __libc_free(ptr);
}
void operator delete(void* ptr, std::size_t /*size*/) noexcept {
  __libc_free(ptr);
}
void operator delete[](void* ptr, std::size_t /*size*/) noexcept {
  __libc_free(ptr);
}
#endif  // !IKINQP_TEST_ASAN
