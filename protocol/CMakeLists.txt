# The protocol between processes: the only code that turns LCM messages into the core's typed
# inputs, with one set of rules for every executable.
#   ikinqp_lcm_url  - the URL rule (no dependencies; the scenario loader uses it)
#   ikinqp_protocol - limits, wire scan, decoding and checks, refusal codes, wire values, names
add_library(ikinqp_lcm_url STATIC lcm_url.cc)
target_include_directories(ikinqp_lcm_url PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_lcm_url PRIVATE ikinqp_warnings)

add_library(ikinqp_protocol STATIC checks.cc decoder.cc refusal.cc wire_scan.cc)
target_include_directories(ikinqp_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_protocol
  PUBLIC ikinqp_lcm_url ikinqp_lcmtypes ikinqp_common ikinqp_geom PRIVATE ikinqp_warnings)
