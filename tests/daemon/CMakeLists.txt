# Tests of daemon/ and tools/: unit tests of the pure parts (each links only what it needs) and
# process tests (real processes and LCM, inside a private network namespace via netns-run).
function(ikinqp_daemon_test name)
  add_executable(daemon_${name} ${name}.cc)
  target_link_libraries(daemon_${name} PRIVATE ${ARGN} GTest::gtest_main ikinqp_warnings)
  gtest_discover_tests(daemon_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX daemon.)
endfunction()

ikinqp_daemon_test(ring_test Threads::Threads)
target_include_directories(daemon_ring_test PRIVATE ${PROJECT_SOURCE_DIR}/daemon)
ikinqp_daemon_test(messages_test ikinqp_daemon_io)
ikinqp_daemon_test(options_test ikinqp_daemon_io ikinqp_tools)
ikinqp_daemon_test(sphere_waypoints_test ikinqp_tools)
