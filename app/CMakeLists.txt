add_executable(stickbend
  main.cpp
  progress.cpp
  shot_labels.cpp
  template_command.cpp
  synth_command.cpp
  eval_command.cpp
  process_command.cpp
  summary_command.cpp
  batch_command.cpp
  demo_command.cpp
  devices_command.cpp
  calibrate_command.cpp
  import_command.cpp
  capture_command.cpp
  bench_command.cpp
  compare_command.cpp
  live_session.cpp
  live_command.cpp)
target_include_directories(stickbend PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend PRIVATE
  stickbend_template stickbend_synth stickbend_analysis stickbend_gpu_runtime stickbend_reconstruction stickbend_capture stickbend_pipeline stickbend_viewer opencv_imgcodecs
  stickbend_bench CLI11::CLI11 stickbend_warnings)
