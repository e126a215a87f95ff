# ikinqp-report on a log written by the test itself: no network.
if(TARGET ikinqp-report)
  add_executable(report_test report_test.cc)
  target_link_libraries(report_test PRIVATE ikinqp_report GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(report_test PRIVATE IKINQP_REPORT_EXE="$<TARGET_FILE:ikinqp-report>")
  add_dependencies(report_test ikinqp-report)
  gtest_discover_tests(report_test DISCOVERY_MODE PRE_TEST TEST_PREFIX report.)
endif()

# ikinqp-replay against real logged runs (ikinqp-logger, private network namespace, root).
if(TARGET ikinqp-replay AND TARGET ikinqp-sim)
  add_executable(report_log_cut log_cut.cc)
  target_link_libraries(report_log_cut PRIVATE ikinqp_lcmtypes ikinqp_warnings)
  foreach(mode lockstep realtime realtime_capped realtime_stalled)
    add_test(NAME process.replay_${mode}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_test.sh ${mode}
        ${PROJECT_SOURCE_DIR}/tests/process/netns-run ${PROJECT_BINARY_DIR}
        ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms.yaml
        "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304" ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(process.replay_${mode} PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  endforeach()
endif()
