# Waypoint and obstacle publishers. ikinqp_tools is their testable part (no LCM, no clock);
# ikinqp_state_clock follows the clock of STATE, which both stamp and pace by.
add_library(ikinqp_tools STATIC obstacle_set.cc sphere_waypoints.cc sweep_plan.cc tool_options.cc)
target_include_directories(ikinqp_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_tools PUBLIC ikinqp_common ikinqp_protocol ikinqp_lcmtypes PRIVATE ikinqp_ctrl ikinqp_warnings)
add_library(ikinqp_state_clock STATIC state_clock.cc)
target_include_directories(ikinqp_state_clock PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_state_clock PUBLIC ikinqp_lcmtypes PRIVATE ikinqp_protocol ikinqp_warnings)

add_executable(ikinqp-waypoints waypoints_main.cc outcome_listener.cc)
target_link_libraries(ikinqp-waypoints PRIVATE ikinqp_tools ikinqp_state_clock ikinqp_warnings)
add_executable(ikinqp-obstacles obstacles_main.cc)
target_link_libraries(ikinqp-obstacles PRIVATE ikinqp_tools ikinqp_state_clock ikinqp_warnings)
add_subdirectory(report)
add_subdirectory(logger)

# ikinqp-replay (tools/replay): reruns a logged run through the daemon cycle.
add_subdirectory(replay)
