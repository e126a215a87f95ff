# ikinqp-logger: records an LCM network into a log; ikinqp_log_recorder is its testable part.
add_library(ikinqp_log_recorder STATIC log_recorder.cc)
target_include_directories(ikinqp_log_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ikinqp_log_recorder PUBLIC ikinqp_lcmtypes PRIVATE ikinqp_warnings)

add_executable(ikinqp-logger logger_main.cc)
target_link_libraries(ikinqp-logger PRIVATE ikinqp_log_recorder ikinqp_lcm_url ikinqp_warnings)
