# ikinqp-report on a log written by the test itself: no network.
if(TARGET ikinqp-report)
  add_executable(report_test report_test.cc)
  target_link_libraries(report_test PRIVATE ikinqp_report GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(report_test PRIVATE IKINQP_REPORT_EXE="$<TARGET_FILE:ikinqp-report>")
  add_dependencies(report_test ikinqp-report)
  gtest_discover_tests(report_test DISCOVERY_MODE PRE_TEST TEST_PREFIX report.)
endif()
