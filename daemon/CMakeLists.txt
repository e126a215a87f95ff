# ikinqp-daemon: the fixed-rate LCM adapter around ikinqp::Controller (DESIGN.md section 5).
# ikinqp_daemon_io holds what does not need the controller (rings, LCM, options,
# pacing), so its tests build on their own; ikinqp_daemon adds the cycle.
add_library(ikinqp_daemon_io STATIC lcm_io.cc options.cc realtime.cc state_stream.cc)
target_include_directories(ikinqp_daemon_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_daemon_io
  PUBLIC ikinqp_lcmtypes ikinqp_common ikinqp_protocol Threads::Threads PRIVATE ikinqp_warnings)

# The cycle needs the controller and its collision world.
if(TARGET ikinqp_setup AND EXISTS ${PROJECT_SOURCE_DIR}/include/ikinqp/collision.h)
  add_library(ikinqp_daemon STATIC daemon.cc)
  target_link_libraries(ikinqp_daemon
    PUBLIC ikinqp_daemon_io ikinqp_setup PRIVATE PkgConfig::SYSTEMD ikinqp_warnings)
  add_executable(ikinqp-daemon main.cc)
  target_link_libraries(ikinqp-daemon PRIVATE ikinqp_daemon ikinqp_warnings)
endif()
