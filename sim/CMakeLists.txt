# ikinqp-sim: the MuJoCo 2.2 process standing in for the Gen3 hardware (DESIGN.md section 5).
# Everything but main() is in ikinqp_sim so tests drive it in-process, without LCM or a clock.
find_package(ZLIB REQUIRED)

add_library(ikinqp_sim STATIC
  arm_layout.cc
  computed_torque.cc
  contact_monitor.cc
  mjcf_builder.cc
  mujoco_model.cc
  obstacle_pool.cc
  simulator.cc)
target_include_directories(ikinqp_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# MuJoCo's headers are not -Wconversion clean: include them as system headers.
get_target_property(IKINQP_MUJOCO_INCLUDES mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(ikinqp_sim SYSTEM PUBLIC ${IKINQP_MUJOCO_INCLUDES})
target_link_libraries(ikinqp_sim
  PUBLIC ikinqp_common mujoco::mujoco Eigen3::Eigen
  PRIVATE ikinqp_urdfdom ikinqp_warnings)
