# Code shared by the adapters (daemon, sim, tools); not part of the core, which reads no files.
#   ikinqp_common - scenario files (yaml-cpp)
#   ikinqp_setup  - a controller from a scenario (links the whole core)
add_library(ikinqp_common STATIC scenario.cc)
target_include_directories(ikinqp_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_common PUBLIC ikinqp_shape yaml-cpp PRIVATE ikinqp_urdfdom ikinqp_warnings)

if(EXISTS ${PROJECT_SOURCE_DIR}/src/controller.cc)
  add_library(ikinqp_setup STATIC controller_setup.cc)
  target_link_libraries(ikinqp_setup PUBLIC ikinqp_common ikinqp PRIVATE ikinqp_warnings)
endif()
