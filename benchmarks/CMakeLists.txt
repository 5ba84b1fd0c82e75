# Benchmarks: programs that time stages on realistic inputs and print (and write as JSON) what they
# measured. Not tests: they assert nothing.

# What `stickbend bench` and `compare` measure with (the app holds only their command lines): the
# shot's frames in memory, the pipeline run per backend, the peers and the sweep. The peers'
# Open3D ICP and OpenCV DIS flow are linked here and nowhere else in the app.
add_library(stickbend_bench STATIC stats.cpp shot_frames.cpp backend_run.cpp peers.cpp sweep.cpp)
target_include_directories(stickbend_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_bench
  PUBLIC stickbend_pipeline stickbend_capture stickbend_template nlohmann_json::nlohmann_json opencv_core
  PRIVATE Open3D::Open3D opencv_video opencv_imgproc stickbend_fem_gpu stickbend_fem_synthetic stickbend_synth
          stickbend_gpu_runtime stickbend_reconstruction stickbend_warnings)

# The bend step: CPU reference and GPU solvers over a synthetic shot (fem_gpu/README.md).
add_executable(fem_bench fem_bench.cpp)
target_link_libraries(fem_bench PRIVATE stickbend_fem_gpu stickbend_fem_synthetic stickbend_synth CLI11::CLI11 stickbend_warnings)
