# The package as others use it (label "install"): `cmake --install` into a prefix under this
# build tree, examples/ configured against it as a separate project (find_package(ikinqp)) and
# run, the installed systemd units verified, and a configure of the core alone with the lookups
# of LCM, MuJoCo, GLFW and libsystemd made to fail, then its unit tests. The nested builds use
# the same compiler launcher (ccache) and keep their directories, so a rerun is quick.
# IKINQP_TEST_INSTALL=OFF leaves them out (the nested core build sets it: no recursion).
option(IKINQP_TEST_INSTALL "Tests of the installed package (nested configure and build)" ON)
# Under IKINQP_SANITIZE the installed libraries carry the sanitizers, which a plain consumer does
# not link: the packaging is the plain build's to check.
if(NOT IKINQP_TEST_INSTALL OR IKINQP_SANITIZE)
  return()
endif()

set(work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(script ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh)
set(common_env
  "CMAKE=${CMAKE_COMMAND}" "CTEST=${CMAKE_CTEST_COMMAND}" "SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "BUILD_DIR=${PROJECT_BINARY_DIR}" "WORK=${work}" "BUILD_TYPE=${CMAKE_BUILD_TYPE}"
  "LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")

add_test(NAME install.prefix COMMAND ${script} prefix)
set_tests_properties(install.prefix PROPERTIES FIXTURES_SETUP ikinqp_prefix TIMEOUT 120)
add_test(NAME install.example COMMAND ${script} example)
set_tests_properties(install.example PROPERTIES FIXTURES_REQUIRED ikinqp_prefix TIMEOUT 180)
if(TARGET ikinqp-daemon AND TARGET ikinqp-sim)
  add_test(NAME install.systemd_verify COMMAND ${script} systemd)
  set_tests_properties(install.systemd_verify PROPERTIES FIXTURES_REQUIRED ikinqp_prefix
    TIMEOUT 60)
endif()
add_test(NAME install.core_only COMMAND ${script} core)
# A first run compiles the core and its tests (ccache: later runs hit); this is the backstop.
set_tests_properties(install.core_only PROPERTIES TIMEOUT 900)
set_tests_properties(install.prefix install.example install.core_only PROPERTIES
  LABELS install ENVIRONMENT "${common_env}")
if(TEST install.systemd_verify)
  set_tests_properties(install.systemd_verify PROPERTIES LABELS install
    ENVIRONMENT "${common_env}")
endif()
