# Tests of the tools' clock: unit tests of the sweep's path, of --wall-clock and of StateClock (LCM
# in process, memq://), and a process test of a lockstep sweep read back from an ikinqp-logger log.
function(ikinqp_tools_test name)
  add_executable(tools_${name} ${name}.cc)
  target_link_libraries(tools_${name} PRIVATE ${ARGN} GTest::gtest_main ikinqp_warnings)
  gtest_discover_tests(tools_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX tools.)
endfunction()

ikinqp_tools_test(sweep_plan_test ikinqp_tools)
ikinqp_tools_test(clock_options_test ikinqp_tools)
ikinqp_tools_test(state_clock_test ikinqp_state_clock)
ikinqp_tools_test(obstacle_set_test ikinqp_tools)
ikinqp_tools_test(log_recorder_test ikinqp_log_recorder)
add_test(NAME process.log_recorder_udpm
  COMMAND ${PROJECT_SOURCE_DIR}/tests/process/netns-run --timeout 60
    -- $<TARGET_FILE:tools_log_recorder_test>)
set_tests_properties(process.log_recorder_udpm PROPERTIES
  ENVIRONMENT "IKINQP_TEST_LCM_URL=udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")

if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_executable(tools_sweep_log_check sweep_log_check.cc)
  target_link_libraries(tools_sweep_log_check PRIVATE ikinqp_common ikinqp_lcmtypes ikinqp_warnings)
  target_include_directories(tools_sweep_log_check PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  set(config ${PROJECT_SOURCE_DIR}/config/scenario2_sphere.yaml)
  add_test(NAME process.tools_sweep_state_clock
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_clock_test.sh ${PROJECT_SOURCE_DIR}/tests/process/netns-run
      $<TARGET_FILE:ikinqp-sim> $<TARGET_FILE:ikinqp-daemon> $<TARGET_FILE:ikinqp-wait-cycles>
      $<TARGET_FILE:ikinqp-obstacles> $<TARGET_FILE:tools_sweep_log_check>
      $<TARGET_FILE:ikinqp-logger> ${config}
      "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304" ${CMAKE_CURRENT_BINARY_DIR}/sweep_state_clock.lcmlog)
  # Alone, like the replay tests: its niced lockstep loop beside a busy test would crawl.
  set_tests_properties(process.tools_sweep_state_clock PROPERTIES RUN_SERIAL TRUE)
endif()
