# The protocol between processes: the only code that turns LCM messages into the core's typed
# inputs, with one set of rules for every executable.
#   ikinqp_lcm_url  - the URL rule (no dependencies; the scenario loader uses it)
#   ikinqp_protocol - limits, wire scan, decoding and checks, refusal codes, wire values, names
add_library(ikinqp_lcm_url STATIC lcm_url.cc)
# Installed with the scenario library, which links it; its header is not installed.
target_include_directories(ikinqp_lcm_url PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(ikinqp_lcm_url PRIVATE $<BUILD_INTERFACE:ikinqp_warnings>)
set_target_properties(ikinqp_lcm_url PROPERTIES EXPORT_NAME lcm_url)

# The rest needs the message types: only with the processes.
if(NOT TARGET ikinqp_lcmtypes)
  return()
endif()
add_library(ikinqp_protocol STATIC checks.cc decoder.cc refusal.cc wire_scan.cc)
target_include_directories(ikinqp_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_protocol
  PUBLIC ikinqp_lcm_url ikinqp_lcmtypes ikinqp_common ikinqp_geom PRIVATE ikinqp_warnings)
