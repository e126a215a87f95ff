# cmake --install: the core's (and the scenario library's) static libraries, headers and the
# exported ikinqp:: targets with ikinqpConfig.cmake; the executables; the Gen3 description and
# the scenarios, the plotting script and the README under share/; the systemd units with the
# installed paths, and the sysctl setting their LCM receive buffers need.
include(CMakePackageConfigHelpers)

set(IKINQP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/ikinqp)
set(IKINQP_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/ikinqp)
set(IKINQP_SYSTEMD_UNIT_DIR lib/systemd/system CACHE STRING
  "Where the systemd units go, relative to the prefix (systemd reads /usr/local/lib/systemd/system)")
set(IKINQP_SYSCTL_DIR lib/sysctl.d CACHE STRING
  "Where the sysctl settings go, relative to the prefix (systemd-sysctl reads /usr/local/lib/sysctl.d)")

set(IKINQP_EXPORTED ikinqp ikinqp_shape ikinqp_qp ikinqp_geom ikinqp_ctrl)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/ikinqp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
if(IKINQP_BUILD_SCENARIO)
  list(APPEND IKINQP_EXPORTED ikinqp_common ikinqp_lcm_url)
  if(TARGET ikinqp_setup)
    list(APPEND IKINQP_EXPORTED ikinqp_setup)
  endif()
  # Like the core's: linkable into a consumer's shared library.
  set_target_properties(ikinqp_common ikinqp_lcm_url PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(TARGET ikinqp_setup)
    set_target_properties(ikinqp_setup PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/ikinqp_common
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
endif()
install(TARGETS ${IKINQP_EXPORTED} EXPORT ikinqpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT ikinqpTargets NAMESPACE ikinqp:: DESTINATION ${IKINQP_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/ikinqpConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ikinqpConfig.cmake
  INSTALL_DESTINATION ${IKINQP_INSTALL_CMAKEDIR}
  PATH_VARS IKINQP_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ikinqpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ikinqpConfig.cmake ${PROJECT_BINARY_DIR}/ikinqpConfigVersion.cmake
  DESTINATION ${IKINQP_INSTALL_CMAKEDIR})

# The scenarios name the description by a path relative to themselves (gen3/gen3.urdf): the
# layout of config/ is kept.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${IKINQP_INSTALL_DATADIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

foreach(exe ikinqp-daemon ikinqp-sim ikinqp-waypoints ikinqp-obstacles ikinqp-report
    ikinqp-wait-cycles ikinqp-replay ikinqp-logger)
  if(TARGET ${exe})
    install(TARGETS ${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
if(TARGET ikinqp-report)
  # Where ikinqp-report looks for it (IKINQP_PLOTS_FROM_BINDIR, tools/report/CMakeLists.txt).
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/report_plots.py
    DESTINATION ${IKINQP_INSTALL_DATADIR})
endif()

# The units name the installed paths, so they are written at install time: `cmake --install
# --prefix P` gets P's paths (as GNUInstallDirs makes them, /etc for the prefix /usr).
foreach(unit daemon sim)
  if(TARGET ikinqp-${unit})
    set(in ${PROJECT_SOURCE_DIR}/systemd/ikinqp-${unit}.service)
    set(out ${PROJECT_BINARY_DIR}/systemd/ikinqp-${unit}.service)
    install(CODE "
      set(CMAKE_INSTALL_FULL_BINDIR \${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR})
      set(CMAKE_INSTALL_FULL_DOCDIR \${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR})
      set(CMAKE_INSTALL_FULL_SYSCONFDIR \${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR})
      if(\${CMAKE_INSTALL_PREFIX} STREQUAL /usr AND \"${CMAKE_INSTALL_SYSCONFDIR}\" STREQUAL etc)
        set(CMAKE_INSTALL_FULL_SYSCONFDIR /etc)
      endif()
      configure_file(${in} ${out} @ONLY)")
    install(FILES ${out} DESTINATION ${IKINQP_SYSTEMD_UNIT_DIR})
  endif()
endforeach()
if(IKINQP_BUILD_DAEMON OR IKINQP_BUILD_SIM OR IKINQP_BUILD_TOOLS)
  install(FILES ${PROJECT_SOURCE_DIR}/systemd/60-ikinqp.conf DESTINATION ${IKINQP_SYSCTL_DIR})
endif()
