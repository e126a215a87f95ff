# ikinqp-replay: reruns a logged run through the daemon's own cycle (ikinqp_daemon on memq://).
if(TARGET ikinqp_daemon)
  add_executable(ikinqp-replay replay_main.cc)
  target_link_libraries(ikinqp-replay PRIVATE ikinqp_daemon ikinqp_warnings)
endif()
