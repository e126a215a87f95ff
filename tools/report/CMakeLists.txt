# ikinqp-report: reads an lcm-logger log; ikinqp_report is its testable part (no network).
add_library(ikinqp_report STATIC report.cc run_command.cc)
target_include_directories(ikinqp_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_report PUBLIC ikinqp_lcmtypes PRIVATE ikinqp_warnings)

add_executable(ikinqp-report report_main.cc)
target_link_libraries(ikinqp-report PRIVATE ikinqp_report ikinqp_common ikinqp_geom ikinqp_warnings)
# Installed, the plotting script is found relative to the executable (cmake/Install.cmake puts
# it there); in the build tree, in the sources.
file(RELATIVE_PATH IKINQP_PLOTS_FROM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR}
  ${CMAKE_INSTALL_FULL_DATADIR}/ikinqp/report_plots.py)
target_compile_definitions(ikinqp-report PRIVATE IKINQP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  IKINQP_PLOTS_FROM_BINDIR="${IKINQP_PLOTS_FROM_BINDIR}")

# The demo's driver: waits for the daemon, sends the waypoints, waits for N more cycles.
add_executable(ikinqp-wait-cycles wait_cycles_main.cc)
target_link_libraries(ikinqp-wait-cycles PRIVATE ikinqp_report ikinqp_lcmtypes ikinqp_lcm_url ikinqp_warnings)

# The log's gaps by channel and --compare (issue 11).
target_sources(ikinqp_report PRIVATE gaps.cc compare.cc)
