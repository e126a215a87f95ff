# Process-level tests: real processes, real LCM, each inside a private network namespace
# created by netns-run (UDP multicast on loopback only, ttl=0).
set(IKINQP_NETNS_RUN ${CMAKE_CURRENT_SOURCE_DIR}/netns-run)
set(IKINQP_TEST_LCM_URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")

add_executable(lcm_roundtrip lcm_roundtrip.cc)
target_link_libraries(lcm_roundtrip PRIVATE ikinqp_lcmtypes ikinqp_warnings)
add_test(NAME process.lcm_roundtrip
  COMMAND ${IKINQP_NETNS_RUN} --timeout 60
    --service "$<TARGET_FILE:lcm_roundtrip> send '${IKINQP_TEST_LCM_URL}'"
    -- $<TARGET_FILE:lcm_roundtrip> receive ${IKINQP_TEST_LCM_URL})

# Two hosts: two network namespaces joined by a veth pair, the sim on one, the daemon, the
# waypoint tool and ikinqp-logger on the other, over udpm with ttl=1 (lcm.allow_remote); compared
# with the same run on one host, and with ttl=0 on the same pair (nothing may cross).
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_test(NAME process.multihost
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh
      $<TARGET_FILE:ikinqp-sim> $<TARGET_FILE:ikinqp-daemon> $<TARGET_FILE:ikinqp-waypoints>
      $<TARGET_FILE:ikinqp-wait-cycles> $<TARGET_FILE:ikinqp-report> $<TARGET_FILE:ikinqp-logger>
      ${PROJECT_SOURCE_DIR}/config/scenario2_sphere.yaml)
  # The script bounds each of its steps (about 30 s in all here); this is the backstop.
  set_tests_properties(process.multihost PROPERTIES LABELS process TIMEOUT 600)
endif()

# The daemon's STATE stream across process deaths (tests/process/restart_driver.cc): the driver
# starts, kills (-9) and restarts the sim and the daemon itself inside one namespace, runs a second
# STATE publisher, and checks STATE, COMMAND and STATUS as any listener sees them.
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_executable(restart_driver restart_driver.cc restart_support.cc)
  target_link_libraries(restart_driver PRIVATE ikinqp ikinqp_common ikinqp_lcmtypes
    ikinqp_warnings)
  foreach(mode sim_kill daemon_kill other_lockstep other_realtime)
    add_test(NAME process.restart_${mode}
      COMMAND ${IKINQP_NETNS_RUN} --timeout 90
        -- $<TARGET_FILE:restart_driver> ${mode} $<TARGET_FILE:ikinqp-sim>
          $<TARGET_FILE:ikinqp-daemon> $<TARGET_FILE:ikinqp-waypoints>
          ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms.yaml ${IKINQP_TEST_LCM_URL})
    set_tests_properties(process.restart_${mode} PROPERTIES LABELS process TIMEOUT 110)
  endforeach()
endif()

# Fuzz (tests/process/fuzz_driver.cc): during a closed-loop lockstep run of the two-arm scenario
# (with its obstacle set) with waypoints queued, a burst of bad packets (random, cut, other
# fingerprints, fragmented, wrong counts and lengths, NaN, flipped bytes; OBSTACLE SETs too, and
# valid SETs far away) on every channel the sim and the daemon read; the driver checks that both
# go on, count every refusal by code, take the valid SETs and stay within their memory.
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_executable(fuzz_driver fuzz_driver.cc)
  target_link_libraries(fuzz_driver PRIVATE ikinqp_protocol ikinqp_tools ikinqp_common
    ikinqp_lcmtypes ikinqp_warnings)
  set(fuzz_config ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms_sets.yaml)
  set(fuzz_sim_log ${CMAKE_CURRENT_BINARY_DIR}/fuzz_sim.stderr)
  add_test(NAME process.fuzz
    COMMAND ${IKINQP_NETNS_RUN} --timeout 110
      --service "exec $<TARGET_FILE:ikinqp-sim> --config ${fuzz_config} --lockstep --lcm-url '${IKINQP_TEST_LCM_URL}' 2>${fuzz_sim_log}"
      --service "$<TARGET_FILE:ikinqp-daemon> --config ${fuzz_config} --lockstep --lcm-url '${IKINQP_TEST_LCM_URL}'"
      -- $<TARGET_FILE:fuzz_driver> ${fuzz_config} ${IKINQP_TEST_LCM_URL} ${fuzz_sim_log})
  set_tests_properties(process.fuzz PROPERTIES LABELS process TIMEOUT 120)
endif()

# Obstacle sets (issue 14, tests/process/obstacle_set_test.sh): 300 spheres streamed at 30 Hz
# while the two arms follow waypoints, lockstep and in real time; the sim mirrors them and reports
# no contact, the daemon sees their pairs and refuses nothing, and the log replays bit-identically.
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim AND TARGET ikinqp-replay)
  add_executable(obstacle_set_check obstacle_set_check.cc)
  target_link_libraries(obstacle_set_check PRIVATE ikinqp_common ikinqp_lcmtypes ikinqp_warnings)
  target_include_directories(obstacle_set_check PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # Real time only in the normal build: a sanitized daemon cannot keep 1 kHz with 300 spheres near
  # the arms (2,664 cycles for the sim's 7,529 steps in one run), so the drifting cloud reaches
  # the arms and the sim reports contacts: a test of the machine, not of the code. Lockstep runs in
  # both.
  set(modes lockstep realtime)
  if(IKINQP_SANITIZE)
    set(modes lockstep)
  endif()
  foreach(mode ${modes})
    set(name process.obstacle_set_stream)
    if(mode STREQUAL realtime)
      set(name process.obstacle_set_stream_realtime)
    endif()
    add_test(NAME ${name}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/obstacle_set_test.sh ${mode} ${IKINQP_NETNS_RUN}
        ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/config/scenario3_two_arms_sets.yaml
        ${IKINQP_TEST_LCM_URL} ${CMAKE_CURRENT_BINARY_DIR})
    # Alone, like the replay tests: a run beside a busy test would crawl (or, in real time, the
    # logger would lose packets).
    set_tests_properties(${name} PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  endforeach()
endif()
