# Per-frame reconstruction stages. Each has a CPU reference and, where the work is
# frame-parallel, a GPU implementation behind the same interface (*_gpu.cpp); the GPU files use
# the Vulkan-free sb::gpu API, so nothing here includes Vulkan headers. Open3D's heavy headers
# stay in global_alignment.cpp (and the benchmark).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d features2d)
find_package(embree 3 REQUIRED GLOBAL)
find_package(Open3D REQUIRED GLOBAL)
find_package(OpenMP REQUIRED COMPONENTS CXX)  # Open3D's runtime: global alignment sets its thread count
add_library(stickbend_reconstruction STATIC
  stereo.cpp
  sgm.cpp
  sgm_gpu.cpp
  device_cloud.cpp
  motion_mask.cpp
  motion_mask_gpu.cpp
  surface_correspondence.cpp
  surface_correspondence_gpu.cpp
  icp.cpp
  icp_gpu.cpp
  global_alignment.cpp
  medial_axis.cpp
  medial_axis_gpu.cpp
  curve_ransac.cpp
  curve_ransac_gpu.cpp
  coverage.cpp)
target_include_directories(stickbend_reconstruction PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stickbend_reconstruction
  PUBLIC stickbend_gpu_runtime stickbend_geometry Eigen3::Eigen opencv_core
  PRIVATE stickbend_shaders nanoflann::nanoflann opencv_imgproc opencv_calib3d opencv_features2d embree Open3D::Open3D OpenMP::OpenMP_CXX
          stickbend_warnings)
# The curve scorer must round exactly like the shader (which marks its arithmetic `precise`):
# no fused multiply-add.
set_source_files_properties(curve_ransac.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
