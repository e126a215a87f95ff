# ikinqp-sim: the MuJoCo 2.2 process standing in for the Gen3 hardware (DESIGN.md section 5).
# Everything but main() is in ikinqp_sim so tests drive it in-process, without LCM or a clock.
find_package(ZLIB REQUIRED)

add_library(ikinqp_sim STATIC
  arm_layout.cc
  computed_torque.cc
  contact_monitor.cc
  lcm_bridge.cc
  lcm_messages.cc
  mjcf_builder.cc
  mujoco_model.cc
  obstacle_pool.cc
  options.cc
  png_writer.cc
  renderer.cc
  run_loop.cc
  simulator.cc)
target_include_directories(ikinqp_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# MuJoCo's headers are not -Wconversion clean: include them as system headers.
get_target_property(IKINQP_MUJOCO_INCLUDES mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(ikinqp_sim SYSTEM PUBLIC ${IKINQP_MUJOCO_INCLUDES})
target_link_libraries(ikinqp_sim
  PUBLIC ikinqp_common ikinqp_protocol ikinqp_lcmtypes mujoco::mujoco Eigen3::Eigen
  PRIVATE ikinqp_urdfdom glfw ZLIB::ZLIB ikinqp_warnings)

add_executable(ikinqp-sim main.cc)
target_link_libraries(ikinqp-sim PRIVATE ikinqp_sim ikinqp_warnings)

