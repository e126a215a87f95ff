# Every dependency is a Debian 12 package; a missing one stops configuration with the package to
# install (scripts/test and scripts/demo install them). Each is looked for only when a part that
# needs it is built (IKINQP_BUILD_* in CMakeLists.txt): the core alone looks for Eigen, urdfdom
# and libccd, the scenario library adds yaml-cpp.
find_package(PkgConfig QUIET)

function(ikinqp_missing what package)
  message(FATAL_ERROR
    "${what} not found: install the Debian package '${package}' "
    "(apt-get install ${package}), or run scripts/test as root, which installs it.")
endfunction()

if(NOT PKG_CONFIG_FOUND)
  ikinqp_missing("pkg-config" "pkg-config")
endif()

find_package(Threads REQUIRED)

# The core (src/).
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  ikinqp_missing("Eigen3" "libeigen3-dev")
endif()

find_package(urdfdom QUIET)
if(NOT urdfdom_FOUND AND NOT urdfdom_LIBRARIES)
  ikinqp_missing("urdfdom" "liburdfdom-dev")
endif()
add_library(ikinqp_urdfdom INTERFACE)
target_include_directories(ikinqp_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(ikinqp_urdfdom INTERFACE ${urdfdom_LIBRARIES})

pkg_check_modules(CCD QUIET IMPORTED_TARGET ccd)
if(NOT CCD_FOUND)
  ikinqp_missing("libccd (pkg-config ccd)" "libccd-dev")
endif()

# The scenario library (common/): description, collision and scenario files.
if(IKINQP_BUILD_SCENARIO)
  find_package(yaml-cpp QUIET)
  if(NOT TARGET yaml-cpp)
    ikinqp_missing("yaml-cpp" "libyaml-cpp-dev")
  endif()
endif()

# The processes and their message types (daemon/, sim/, tools/, lcmtypes/, protocol/).
if(IKINQP_NEEDS_LCM)
  pkg_check_modules(LCM QUIET IMPORTED_TARGET lcm)
  if(NOT LCM_FOUND)
    ikinqp_missing("LCM (pkg-config lcm)" "liblcm-dev")
  endif()
  find_program(LCM_GEN lcm-gen)
  if(NOT LCM_GEN)
    ikinqp_missing("lcm-gen" "liblcm-bin")
  endif()
  # Optional: a jar of the message types for lcm-spy.
  find_package(Java COMPONENTS Development QUIET)
  find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
endif()

# The sim; the kinematics and distance tests use MuJoCo as their oracle when it is there.
if(IKINQP_BUILD_SIM)
  find_package(mujoco 2.2 QUIET)
  if(NOT TARGET mujoco::mujoco)
    ikinqp_missing("MuJoCo 2.2 (CMake package mujoco)" "libmujoco-dev")
  endif()
  find_package(glfw3 3.3 QUIET)
  if(NOT TARGET glfw)
    ikinqp_missing("GLFW 3" "libglfw3-dev")
  endif()
endif()

if(IKINQP_BUILD_DAEMON)
  pkg_check_modules(SYSTEMD QUIET IMPORTED_TARGET libsystemd)
  if(NOT SYSTEMD_FOUND)
    ikinqp_missing("libsystemd (pkg-config libsystemd)" "libsystemd-dev")
  endif()
endif()

if(IKINQP_BUILD_TESTS)
  find_package(GTest QUIET)
  if(NOT TARGET GTest::gtest_main)
    ikinqp_missing("GoogleTest" "libgtest-dev")
  endif()
endif()

if(IKINQP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(NOT TARGET benchmark::benchmark)
    ikinqp_missing("Google Benchmark" "libbenchmark-dev")
  endif()
endif()
