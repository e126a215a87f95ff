# Waypoint and obstacle publishers. ikinqp_tools is their testable part (no LCM, no clock).
add_library(ikinqp_tools STATIC sphere_waypoints.cc tool_options.cc)
target_include_directories(ikinqp_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_tools PUBLIC ikinqp_common ikinqp_lcmtypes PRIVATE ikinqp_ctrl ikinqp_warnings)

add_executable(ikinqp-waypoints waypoints_main.cc)
target_link_libraries(ikinqp-waypoints PRIVATE ikinqp_tools ikinqp_warnings)
add_executable(ikinqp-obstacles obstacles_main.cc)
target_link_libraries(ikinqp-obstacles PRIVATE ikinqp_tools ikinqp_warnings)
add_subdirectory(report)
