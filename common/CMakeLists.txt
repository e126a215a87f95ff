# Code shared by the adapters (daemon, sim, tools); not part of the core, which reads no files.
#   ikinqp_common - scenario files (yaml-cpp)
#   ikinqp_setup  - a controller from a scenario (links the whole core)
add_library(ikinqp_common STATIC scenario.cc start_check.cc yaml_reader.cc)
target_include_directories(ikinqp_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# ikinqp_geom (kinematics, collision world; no QP, no controller) checks joint counts, limits and
# the start's clearance at load (start_check.h); LCM only for its channel-name limit (a header).
target_link_libraries(ikinqp_common
  PUBLIC ikinqp_shape ikinqp_lcm_url yaml-cpp
  PRIVATE ikinqp_geom $<BUILD_INTERFACE:ikinqp_urdfdom> $<INSTALL_INTERFACE:ikinqp::urdfdom>
    $<BUILD_INTERFACE:ikinqp_warnings>)
# <lcm/lcm.h> for one constant (no LCM library): from the default include path when the core is
# built without the processes, which do not look for LCM then.
target_include_directories(ikinqp_common PRIVATE ${LCM_INCLUDE_DIRS})
set_target_properties(ikinqp_common PROPERTIES EXPORT_NAME scenario)
add_library(ikinqp::scenario ALIAS ikinqp_common)

if(EXISTS ${PROJECT_SOURCE_DIR}/src/controller.cc)
  add_library(ikinqp_setup STATIC controller_setup.cc)
  target_link_libraries(ikinqp_setup PUBLIC ikinqp_common ikinqp
    PRIVATE $<BUILD_INTERFACE:ikinqp_warnings>)
  set_target_properties(ikinqp_setup PROPERTIES EXPORT_NAME controller_setup)
  add_library(ikinqp::controller_setup ALIAS ikinqp_setup)
endif()
