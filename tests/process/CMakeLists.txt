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

# Two hosts: two network namespaces joined by a veth pair, the sim on one, the daemon, the
# waypoint tool and lcm-logger on the other, over udpm with ttl=1 (lcm.allow_remote); compared
# with the same run on one host, and with ttl=0 on the same pair (nothing may cross).
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_test(NAME process.multihost
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh
      $<TARGET_FILE:ikinqp-sim> $<TARGET_FILE:ikinqp-daemon> $<TARGET_FILE:ikinqp-waypoints>
      $<TARGET_FILE:ikinqp-wait-cycles> $<TARGET_FILE:ikinqp-report>
      ${PROJECT_SOURCE_DIR}/config/scenario2_sphere.yaml)
  # The script bounds each of its steps (about 30 s in all here); this is the backstop.
  set_tests_properties(process.multihost PROPERTIES LABELS process TIMEOUT 600)
endif()
