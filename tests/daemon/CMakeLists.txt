# Tests of daemon/ and tools/: unit tests of the pure parts (each links only what it needs) and
# process tests (real processes and LCM, inside a private network namespace via netns-run).
function(ikinqp_daemon_test name)
  add_executable(daemon_${name} ${name}.cc)
  target_link_libraries(daemon_${name} PRIVATE ${ARGN} GTest::gtest_main ikinqp_warnings)
  gtest_discover_tests(daemon_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX daemon.)
endfunction()

ikinqp_daemon_test(ring_test Threads::Threads)
target_include_directories(daemon_ring_test PRIVATE ${PROJECT_SOURCE_DIR}/daemon)
ikinqp_daemon_test(options_test ikinqp_daemon_io ikinqp_tools)
ikinqp_daemon_test(sphere_waypoints_test ikinqp_tools)
ikinqp_daemon_test(realtime_test ikinqp_daemon_io)
# LCM's own receive queue, over udpm in a private network namespace.
add_executable(daemon_lcm_io_test lcm_io_test.cc)
target_link_libraries(daemon_lcm_io_test PRIVATE ikinqp_daemon_io GTest::gtest_main ikinqp_warnings)
target_compile_definitions(daemon_lcm_io_test PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME process.daemon_lcm_queue
  COMMAND ${PROJECT_SOURCE_DIR}/tests/process/netns-run --timeout 60
    -- $<TARGET_FILE:daemon_lcm_io_test>)
set_tests_properties(process.daemon_lcm_queue PROPERTIES
  ENVIRONMENT "IKINQP_TEST_LCM_URL=udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")

# Tests of the whole daemon: only once the controller is there.
if(TARGET ikinqp_daemon)
  add_executable(daemon_alloc_test alloc_test.cc)
  target_link_libraries(daemon_alloc_test PRIVATE ikinqp_daemon GTest::gtest_main ikinqp_warnings)
  target_include_directories(daemon_alloc_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(daemon_alloc_test PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # GLib's slice allocator hands out memory in batches; plain malloc makes LCM's cost countable.
  gtest_discover_tests(daemon_alloc_test DISCOVERY_MODE PRE_TEST TEST_PREFIX daemon.
    PROPERTIES ENVIRONMENT "G_SLICE=always-malloc")
  add_executable(daemon_status_test status_test.cc)
  target_link_libraries(daemon_status_test PRIVATE ikinqp_daemon GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(daemon_status_test PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(daemon_status_test DISCOVERY_MODE PRE_TEST TEST_PREFIX daemon.)
  add_executable(daemon_obstacle_set_test obstacle_set_test.cc)
  target_link_libraries(daemon_obstacle_set_test PRIVATE ikinqp_daemon GTest::gtest_main
    ikinqp_warnings)
  target_compile_definitions(daemon_obstacle_set_test
    PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(daemon_obstacle_set_test DISCOVERY_MODE PRE_TEST TEST_PREFIX daemon.)
endif()

# Process tests: the daemon and the sim in lockstep as services, the driver checking STATUS and
# STATE, all inside a private network namespace (never multicast on the host's).
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  set(daemon_netns_run ${PROJECT_SOURCE_DIR}/tests/process/netns-run)
  set(daemon_test_url "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")
  add_executable(daemon_driver daemon_driver.cc)
  target_link_libraries(daemon_driver PRIVATE ikinqp ikinqp_common ikinqp_lcmtypes ikinqp_warnings)
  foreach(mode reach reject obstacle)
    set(config ${PROJECT_SOURCE_DIR}/config/scenario2_sphere.yaml)
    if(mode STREQUAL obstacle)
      # One arm and the floor: only the flying sphere can come close.
      set(config ${PROJECT_SOURCE_DIR}/config/scenario1_floor.yaml)
    endif()
    set(driver_args ${config} ${daemon_test_url})
    if(mode STREQUAL reach)
      list(APPEND driver_args $<TARGET_FILE:ikinqp-waypoints>)
    endif()
    add_test(NAME process.daemon_${mode}
      COMMAND ${daemon_netns_run} --timeout 150
        --service "$<TARGET_FILE:ikinqp-sim> --config ${config} --lockstep --lcm-url '${daemon_test_url}'"
        --service "$<TARGET_FILE:ikinqp-daemon> --config ${config} --lockstep --lcm-url '${daemon_test_url}'"
        -- $<TARGET_FILE:daemon_driver> ${mode} ${driver_args})
  endforeach()
  # Real time, both processes paced by their clocks; the driver stops each in turn (the sim must
  # come first: the driver finds the pids in NETNS_RUN_PIDS in this order).
  set(config ${PROJECT_SOURCE_DIR}/config/scenario1_floor.yaml)
  add_test(NAME process.daemon_faults
    COMMAND ${daemon_netns_run} --timeout 120
      --service "$<TARGET_FILE:ikinqp-sim> --config ${config} --realtime --lcm-url '${daemon_test_url}'"
      --service "$<TARGET_FILE:ikinqp-daemon> --config ${config} --lcm-url '${daemon_test_url}'"
      -- $<TARGET_FILE:daemon_driver> faults ${config} ${daemon_test_url})
endif()
