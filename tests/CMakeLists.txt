# tests/unit/<file>_test.cc mirrors src/<file>.cc; one executable per file.
# A test links only the area it tests, so each area builds on its own.
file(GLOB IKINQP_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cc)
foreach(test_source ${IKINQP_UNIT_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  if(test_name MATCHES "^qp_")
    target_link_libraries(${test_name} PRIVATE ikinqp_qp)
  elseif(test_name MATCHES "^(kinematics|shape|distance|collision|urdf)")
    # MuJoCo is the independent oracle for kinematics and distances.
    target_link_libraries(${test_name} PRIVATE ikinqp_geom ikinqp_common mujoco::mujoco)
  else()
    target_link_libraries(${test_name} PRIVATE ikinqp ikinqp_common $<TARGET_NAME_IF_EXISTS:ikinqp_setup>)
  endif()
  target_link_libraries(${test_name} PRIVATE GTest::gtest_main ikinqp_warnings)
  target_include_directories(${test_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${test_name} PRIVATE
    IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IKINQP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "IKINQP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

# tests/common: the adapters' shared code (scenario loading, LCM helpers).
file(GLOB IKINQP_COMMON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*_test.cc)
foreach(test_source ${IKINQP_COMMON_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE ikinqp_common GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(${test_name} PRIVATE
    IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IKINQP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST)
endforeach()

add_subdirectory(process)
add_subdirectory(sim)
add_subdirectory(daemon)
add_subdirectory(report)
add_subdirectory(protocol)
add_subdirectory(tools)
