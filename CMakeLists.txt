cmake_minimum_required(VERSION 3.22)
project(ikinqp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IKINQP_WERROR "Treat warnings as errors (CI sets this)" OFF)
add_library(ikinqp_warnings INTERFACE)
target_compile_options(ikinqp_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${IKINQP_WERROR}>:-Werror>)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(Sanitizers)

enable_testing()
include(GoogleTest)

add_subdirectory(lcmtypes)
add_subdirectory(src)
add_subdirectory(common)
add_subdirectory(protocol)
add_subdirectory(daemon)
add_subdirectory(sim)
add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
