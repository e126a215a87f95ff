# The core embedded in a program of one's own: a separate project against the installed package,
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
# In the iKinQP tree (IKINQP_BUILD_EXAMPLES) the same targets come from the tree.
cmake_minimum_required(VERSION 3.22)
project(ikinqp_examples LANGUAGES CXX)

if(NOT TARGET ikinqp::ikinqp)
  find_package(ikinqp REQUIRED)
else()
  set(ikinqp_DATA_DIR ${PROJECT_SOURCE_DIR}/../config)
endif()

add_executable(reach_past_obstacle reach_past_obstacle.cc)
target_compile_features(reach_past_obstacle PRIVATE cxx_std_20)
# ikinqp::scenario reads the Gen3 collision file (yaml-cpp); the controller is ikinqp::ikinqp.
target_link_libraries(reach_past_obstacle PRIVATE ikinqp::ikinqp ikinqp::scenario)
target_compile_definitions(reach_past_obstacle PRIVATE IKINQP_DATA_DIR="${ikinqp_DATA_DIR}")
