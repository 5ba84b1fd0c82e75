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
  compare_command.cpp)
target_include_directories(stickbend PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend PRIVATE
  stickbend_template stickbend_synth stickbend_analysis stickbend_gpu_runtime stickbend_reconstruction stickbend_capture stickbend_pipeline stickbend_viewer opencv_imgcodecs
  CLI11::CLI11 stickbend_warnings)
# bench: its peers (Open3D ICP, OpenCV DIS flow) and the FEM solvers, used nowhere else in the app.
target_link_libraries(stickbend PRIVATE Open3D::Open3D opencv_video stickbend_fem_gpu stickbend_fem_synthetic)
