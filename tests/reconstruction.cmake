# Tests of the per-frame reconstruction stages (reconstruction/): each CPU reference against
# known answers on small inputs, GPU parity on the same input (skips without a Vulkan device),
# Middlebury stereo, and accuracy on a synthetic shot (CPU only).
stickbend_add_test(motion_mask_test
  SOURCES motion_mask_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(surface_correspondence_test
  SOURCES surface_correspondence_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(icp_test
  SOURCES icp_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(curve_ransac_test
  SOURCES curve_ransac_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(motion_mask_gpu_test
  SOURCES motion_mask_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(surface_correspondence_gpu_test
  SOURCES surface_correspondence_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(medial_axis_gpu_test
  SOURCES medial_axis_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(icp_gpu_test
  SOURCES icp_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(curve_ransac_gpu_test
  SOURCES curve_ransac_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(sgm_gpu_test
  SOURCES sgm_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_synth stickbend_capture opencv_imgcodecs
  LABELS gpu reconstruction)
stickbend_add_test(stereo_test
  SOURCES stereo_test.cpp
  LIBS stickbend_reconstruction opencv_imgcodecs opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(sgm_test
  SOURCES sgm_test.cpp
  LIBS stickbend_reconstruction opencv_imgcodecs opencv_imgproc
  LABELS cpu reconstruction)
stickbend_add_test(stereo_region_test
  SOURCES stereo_region_test.cpp
  LIBS stickbend_pipeline stickbend_reconstruction stickbend_synth stickbend_capture
  LABELS cpu reconstruction
  TIMEOUT 60)  # each about 12 s alone (the shot is made in both)
stickbend_add_test(reconstruction_pipeline_test
  SOURCES reconstruction_pipeline_test.cpp
  LIBS stickbend_reconstruction stickbend_synth stickbend_capture opencv_video opencv_imgproc
  LABELS cpu reconstruction
  TIMEOUT 35)  # 11 s alone at most
# The stage tables (reconstruction/README.md, fem_gpu/README.md) against the files.
stickbend_add_test(layout_test SOURCES layout_test.cpp LABELS cpu)
target_compile_definitions(layout_test PRIVATE STICKBEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
