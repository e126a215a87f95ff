# In-process tests of the sim (no LCM, no clock).
file(GLOB IKINQP_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(test_source ${IKINQP_SIM_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE ikinqp_sim GTest::gtest_main ikinqp_warnings)
  target_include_directories(${test_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${test_name} PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT test_name STREQUAL "render_test")
    gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST)
  endif()
endforeach()

# Rendering needs a display: the test runs under xvfb-run (with-xvfb) and fails (never skips)
# without one.
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  set(IKINQP_SIM_RENDER_COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with-xvfb $<TARGET_FILE:render_test>)
else()
  set(IKINQP_SIM_RENDER_COMMAND $<TARGET_FILE:render_test>)
endif()
add_test(NAME sim_render COMMAND ${IKINQP_SIM_RENDER_COMMAND})
set_tests_properties(sim_render PROPERTIES TIMEOUT 120)

# Process test: ikinqp-sim --lockstep as a service and a driver, over real LCM multicast inside
# a private network namespace (netns-run; ttl=0 and loopback only).
add_executable(sim_lockstep_driver ${PROJECT_SOURCE_DIR}/tests/process/sim_lockstep_driver.cc)
target_link_libraries(sim_lockstep_driver PRIVATE ikinqp_common ikinqp_lcmtypes ikinqp_warnings)
set(IKINQP_SIM_TEST_URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")
add_test(NAME sim_process_lockstep
  COMMAND ${PROJECT_SOURCE_DIR}/tests/process/netns-run --timeout 60
    --service "$<TARGET_FILE:ikinqp-sim> --config ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms.yaml --lockstep --lcm-url '${IKINQP_SIM_TEST_URL}'"
    -- $<TARGET_FILE:sim_lockstep_driver> ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms.yaml
       ${IKINQP_SIM_TEST_URL} 500)
set_tests_properties(sim_process_lockstep PROPERTIES TIMEOUT 90)
