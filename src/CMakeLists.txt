# The core library: no LCM, no MuJoCo, no files or clocks of the daemon.
# Split by area so that each area builds and tests on its own:
#   ikinqp_shape - the primitive shapes (plain data; also used by the scenario loader)
#   ikinqp_qp    - the dense QP solver          (src/qp_*.cc)
#   ikinqp_geom  - kinematics, shapes, distance, collision world
#   ikinqp_ctrl  - trajectories and the controller (everything else)
#   ikinqp       - all of it
file(GLOB IKINQP_QP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/qp_*.cc)
file(GLOB IKINQP_GEOM_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/distance*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/collision*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/urdf*.cc)
file(GLOB IKINQP_ALL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
set(IKINQP_CTRL_SOURCES ${IKINQP_ALL_SOURCES})
list(REMOVE_ITEM IKINQP_CTRL_SOURCES ${IKINQP_QP_SOURCES} ${IKINQP_GEOM_SOURCES}
  ${CMAKE_CURRENT_SOURCE_DIR}/shape.cc "")

function(ikinqp_core_library name)
  set(sources ${ARGN})
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    # Warnings are this tree's own: not in the installed targets.
    target_link_libraries(${name} PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:ikinqp_warnings>)
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${name} INTERFACE Eigen3::Eigen)
  endif()
endfunction()

ikinqp_core_library(ikinqp_shape ${CMAKE_CURRENT_SOURCE_DIR}/shape.cc)
ikinqp_core_library(ikinqp_qp ${IKINQP_QP_SOURCES})
ikinqp_core_library(ikinqp_geom ${IKINQP_GEOM_SOURCES})
if(IKINQP_GEOM_SOURCES)
  # Installed, urdfdom is ikinqp::urdfdom, made by ikinqpConfig.cmake from urdfdom's package.
  target_link_libraries(ikinqp_geom PUBLIC ikinqp_shape $<BUILD_INTERFACE:ikinqp_urdfdom>
    $<INSTALL_INTERFACE:ikinqp::urdfdom> PRIVATE PkgConfig::CCD)
endif()
ikinqp_core_library(ikinqp_ctrl ${IKINQP_CTRL_SOURCES})
if(IKINQP_CTRL_SOURCES)
  target_link_libraries(ikinqp_ctrl PUBLIC ikinqp_qp ikinqp_geom)
endif()

add_library(ikinqp INTERFACE)
target_link_libraries(ikinqp INTERFACE ikinqp_ctrl ikinqp_geom ikinqp_qp)

# ikinqp:: names, in this tree (examples/) as installed (cmake/Install.cmake).
foreach(part shape qp geom ctrl)
  set_target_properties(ikinqp_${part} PROPERTIES EXPORT_NAME ${part})
  add_library(ikinqp::${part} ALIAS ikinqp_${part})
endforeach()
add_library(ikinqp::ikinqp ALIAS ikinqp)
