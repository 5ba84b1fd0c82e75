add_executable(stickbend
  main.cpp
  progress.cpp
  template_command.cpp
  synth_command.cpp
  eval_command.cpp
  demo_command.cpp
  devices_command.cpp)
target_include_directories(stickbend PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend PRIVATE
  stickbend_template stickbend_synth stickbend_analysis stickbend_gpu_runtime stickbend_reconstruction
  CLI11::CLI11 stickbend_warnings)
