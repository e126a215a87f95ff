# tests/protocol/<file>_test.cc mirrors protocol/<file>.cc (decoder_test covers decoder.cc and
# checks.cc); agreement_test runs the daemon's and the sim's real obstacle and waypoint paths on
# one seeded corpus.
function(ikinqp_protocol_test name)
  add_executable(protocol_${name} ${name}.cc)
  target_link_libraries(protocol_${name} PRIVATE ${ARGN} GTest::gtest_main ikinqp_warnings)
  target_include_directories(protocol_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(protocol_${name} PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(protocol_${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX protocol.)
endfunction()

ikinqp_protocol_test(wire_scan_test ikinqp_protocol)
ikinqp_protocol_test(decoder_test ikinqp_protocol)
ikinqp_protocol_test(lcm_url_test ikinqp_lcm_url)
ikinqp_protocol_test(wire_values_test ikinqp_protocol)
ikinqp_protocol_test(refusal_test ikinqp_protocol)

if(TARGET ikinqp_daemon AND TARGET ikinqp_sim)
  ikinqp_protocol_test(agreement_test ikinqp_daemon ikinqp_sim)
endif()
