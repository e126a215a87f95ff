// Whether the test executable is built with AddressSanitizer (cmake/Sanitizers.cmake).
//
// ASan owns malloc and operator new: the allocation counters' replacements (which forward to
// glibc's __libc_* allocator) would hand glibc blocks to ASan's free, and the executable aborts
// before main, so not a single test is discovered. Under ASan the counters are not installed and
// every test that counts allocations skips itself (IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED); the
// normal build still runs them.
#pragma once

#if defined(__SANITIZE_ADDRESS__)  // GCC
#define IKINQP_TEST_ASAN 1
#elif defined(__has_feature)  // Clang
#if __has_feature(address_sanitizer)
#define IKINQP_TEST_ASAN 1
#endif
#endif
#ifndef IKINQP_TEST_ASAN
#define IKINQP_TEST_ASAN 0
#endif

// In a TEST body: skip (with the reason) when allocations cannot be counted.
#define IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED()                                              \
  do {                                                                                      \
    if (IKINQP_TEST_ASAN) {                                                                 \
      GTEST_SKIP() << "AddressSanitizer replaces malloc and operator new, so the test "     \
                      "cannot interpose its allocation counter (the normal build runs it)"; \
    }                                                                                       \
  } while (false)
