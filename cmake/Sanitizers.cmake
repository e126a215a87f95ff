# IKINQP_SANITIZE=ON: every target of the project built with AddressSanitizer (with LeakSanitizer)
# and UndefinedBehaviorSanitizer; `scripts/test --sanitize` configures it in build-asan/.
#
# - -fno-sanitize-recover=undefined: undefined behaviour ends the process, so it fails its test
#   instead of printing a line nobody reads.
# - -fno-omit-frame-pointer: complete stacks in the reports (the fast unwinder follows frames).
# - RelWithDebInfo (-O2 -g, NDEBUG like Release): the code under test is the optimised code; at -O0
#   the closed-loop tests would not finish in CI's time, and -g gives file:line in the reports.
#
# Checks turned off, each with its reason:
# - vptr (-fno-sanitize=vptr): a false positive inside LCM 1.3.1's C++ callbacks. GCC 12's check
#   stops a bare LCM subscriber (no code of ours; memq://, one class-method handler, the handler
#   is called correctly) at lcm-cpp-impl.hpp:108, `(subs->handler->*subs->handlerMethod)(...)`:
#   "member access within address ... which does not point to an object of type
#   'LCMMHUntypedSubscription' ... object has invalid vptr"; Clang 14's check passes the same
#   program. Our drivers and tools subscribe methods the same way and would stop there.
# Nothing else is turned off. Dependencies (LCM, MuJoCo, yaml-cpp, urdfdom, libccd, GLib) are the
# uninstrumented Debian builds: ASan still sees their heap use through its malloc interceptors,
# but not their stack or global overflows.
option(IKINQP_SANITIZE "Build with -fsanitize=address,undefined (scripts/test --sanitize)" OFF)

if(IKINQP_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "IKINQP_SANITIZE needs GCC or Clang (found ${CMAKE_CXX_COMPILER_ID})")
  endif()
  if(NOT CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
    message(WARNING "IKINQP_SANITIZE with CMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}; "
      "scripts/test --sanitize uses RelWithDebInfo")
  endif()
  set(IKINQP_SANITIZE_FLAGS
    -fsanitize=address,undefined
    -fno-sanitize-recover=undefined
    -fno-sanitize=vptr
    -fno-omit-frame-pointer)
  # Directory-wide, before any add_subdirectory: every library, test, tool and generated LCM type.
  add_compile_options(${IKINQP_SANITIZE_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()
