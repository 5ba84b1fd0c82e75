# Tests of the per-frame reconstruction stages (reconstruction/): GPU parity on the same input
# (skips without a Vulkan device), Middlebury stereo, and accuracy on a synthetic shot (CPU only).
stickbend_add_test(reconstruction_gpu_test
  SOURCES reconstruction_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
stickbend_add_test(reconstruction_stereo_test
  SOURCES reconstruction_stereo_test.cpp
  LIBS stickbend_reconstruction opencv_imgcodecs
  LABELS cpu reconstruction)
stickbend_add_test(reconstruction_pipeline_test
  SOURCES reconstruction_pipeline_test.cpp
  LIBS stickbend_reconstruction stickbend_synth stickbend_capture opencv_video opencv_imgproc
  LABELS cpu reconstruction
  TIMEOUT 35)  # 11 s alone at most
