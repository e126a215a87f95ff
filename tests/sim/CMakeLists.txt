# In-process tests of the sim (no LCM, no clock).
file(GLOB IKINQP_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(test_source ${IKINQP_SIM_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE ikinqp_sim GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(${test_name} PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST)
endforeach()
