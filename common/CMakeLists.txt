# Code shared by the adapters (daemon, sim, tools): scenario files (YAML).
# Not part of the core: the core reads no files.
add_library(ikinqp_common STATIC scenario.cc ${PROJECT_SOURCE_DIR}/src/shape.cc)
target_include_directories(ikinqp_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(ikinqp_common PUBLIC Eigen3::Eigen yaml-cpp PRIVATE ikinqp_urdfdom ikinqp_warnings)
