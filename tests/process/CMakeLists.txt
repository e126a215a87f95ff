# Process-level tests: real processes, real LCM, each inside a private network namespace
# created by netns-run (UDP multicast on loopback only, ttl=0).
set(IKINQP_NETNS_RUN ${CMAKE_CURRENT_SOURCE_DIR}/netns-run)
set(IKINQP_TEST_LCM_URL "udpm://239.255.76.67:7667?ttl=0")

add_executable(lcm_roundtrip lcm_roundtrip.cc)
target_link_libraries(lcm_roundtrip PRIVATE ikinqp_lcmtypes ikinqp_warnings)
add_test(NAME process.lcm_roundtrip
  COMMAND ${IKINQP_NETNS_RUN} --timeout 60
    --service "$<TARGET_FILE:lcm_roundtrip> send '${IKINQP_TEST_LCM_URL}'"
    -- $<TARGET_FILE:lcm_roundtrip> receive ${IKINQP_TEST_LCM_URL})
