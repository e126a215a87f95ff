# tests/unit/<file>_test.cc mirrors src/<file>.cc; one executable per file.
# A test links only the area it tests, so each area builds on its own.
file(GLOB IKINQP_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cc)
# Label `long`: tests of many minutes under ASan + UBSan, which scripts/test --sanitize leaves out
# to fit CI (README, "Sanitizers"): the closed loops of 0.5-1.5 M cycles and paper mode's
# finite-difference rerun of one. Their code runs in the shorter tests and in the process tests.
set(IKINQP_LONG_TESTS_controller_test
  "PaperScenarios/ClosedLoop.*:Controller.PaperModeGivesTheSameMotion")
foreach(test_source ${IKINQP_UNIT_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  # Without the sim MuJoCo (the oracle) is not looked for; without common/ no Gen3 files are read.
  if(test_name MATCHES "^(kinematics|distance)" AND NOT TARGET mujoco::mujoco)
    message(STATUS "${test_name}: not built (its oracle, MuJoCo, comes with IKINQP_BUILD_SIM)")
    continue()
  elseif(NOT test_name MATCHES "^qp_" AND NOT TARGET ikinqp_common)
    message(STATUS "${test_name}: not built (it reads the Gen3 files: IKINQP_BUILD_SCENARIO)")
    continue()
  endif()
  add_executable(${test_name} ${test_source})
  if(test_name MATCHES "^qp_")
    target_link_libraries(${test_name} PRIVATE ikinqp_qp)
  elseif(test_name MATCHES "^(kinematics|shape|distance|collision|urdf)")
    # MuJoCo is the independent oracle for kinematics and distances.
    target_link_libraries(${test_name} PRIVATE ikinqp_geom ikinqp_common
      $<TARGET_NAME_IF_EXISTS:mujoco::mujoco>)
  else()
    target_link_libraries(${test_name} PRIVATE ikinqp ikinqp_common $<TARGET_NAME_IF_EXISTS:ikinqp_setup>)
  endif()
  target_link_libraries(${test_name} PRIVATE GTest::gtest_main ikinqp_warnings)
  target_include_directories(${test_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${test_name} PRIVATE
    IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IKINQP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(DEFINED IKINQP_LONG_TESTS_${test_name})
    gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST
      TEST_FILTER "-${IKINQP_LONG_TESTS_${test_name}}"
      PROPERTIES ENVIRONMENT "IKINQP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST
      TEST_FILTER "${IKINQP_LONG_TESTS_${test_name}}"
      PROPERTIES ENVIRONMENT "IKINQP_SOURCE_DIR=${PROJECT_SOURCE_DIR}" LABELS long)
  else()
    gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST
      PROPERTIES ENVIRONMENT "IKINQP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# tests/common: the adapters' shared code (scenario loading, LCM helpers).
file(GLOB IKINQP_COMMON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*_test.cc)
if(NOT TARGET ikinqp_common)
  set(IKINQP_COMMON_TESTS "")
endif()
foreach(test_source ${IKINQP_COMMON_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  # It runs both executables on every broken scenario.
  if(test_name STREQUAL "broken_scenarios_test" AND NOT (TARGET ikinqp-daemon AND TARGET ikinqp-sim))
    continue()
  endif()
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE ikinqp_common GTest::gtest_main ikinqp_warnings)
  target_compile_definitions(${test_name} PRIVATE
    IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IKINQP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${test_name} DISCOVERY_MODE PRE_TEST)
endforeach()

# Each process's tests with that process (the process tests need the tools to drive them).
if(IKINQP_BUILD_TOOLS)
  add_subdirectory(process)
endif()
if(IKINQP_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(IKINQP_BUILD_DAEMON AND IKINQP_BUILD_TOOLS)
  add_subdirectory(daemon)
endif()
if(IKINQP_BUILD_TOOLS)
  add_subdirectory(report)
endif()
if(IKINQP_NEEDS_LCM)
  add_subdirectory(protocol)
endif()
if(IKINQP_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
add_subdirectory(install)
