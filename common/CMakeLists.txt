# Code shared by the adapters (daemon, sim, tools); not part of the core, which reads no files.
#   ikinqp_common - scenario files (yaml-cpp)
#   ikinqp_setup  - a controller from a scenario (links the whole core)
add_library(ikinqp_common STATIC scenario.cc start_check.cc yaml_reader.cc)
target_include_directories(ikinqp_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# ikinqp_geom (kinematics, collision world; no QP, no controller) checks joint counts, limits and
# the start's clearance at load (start_check.h); LCM only for its channel-name limit (a header).
target_link_libraries(ikinqp_common
  PUBLIC ikinqp_shape ikinqp_lcm_url yaml-cpp
  PRIVATE ikinqp_geom ikinqp_urdfdom ikinqp_warnings)
target_include_directories(ikinqp_common PRIVATE ${LCM_INCLUDE_DIRS})

if(EXISTS ${PROJECT_SOURCE_DIR}/src/controller.cc)
  add_library(ikinqp_setup STATIC controller_setup.cc)
  target_link_libraries(ikinqp_setup PUBLIC ikinqp_common ikinqp PRIVATE ikinqp_warnings)
endif()
