# The per-frame pipeline over a shot (`stickbend process`): reconstruction stages, the bend step
# and the result directory, on the CPU references or the GPU stages.
add_library(stickbend_pipeline STATIC shaft_offsets.cpp shaft_offsets_gpu.cpp shaft_curve.cpp bend_search.cpp bend_search_gpu.cpp frame_quality.cpp frame_pipeline.cpp process_shot.cpp)
target_include_directories(stickbend_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_pipeline
  PUBLIC stickbend_reconstruction stickbend_fem_gpu stickbend_template stickbend_capture stickbend_analysis
  PRIVATE stickbend_shaders opencv_imgproc stickbend_warnings)
