# Tests of the per-frame reconstruction stages (reconstruction/): GPU parity on the same input
# (skips without a Vulkan device), Middlebury stereo, and accuracy on synthetic shots.
stickbend_add_test(reconstruction_gpu_test
  SOURCES reconstruction_gpu_test.cpp
  LIBS stickbend_reconstruction stickbend_template opencv_imgproc
  LABELS gpu reconstruction)
