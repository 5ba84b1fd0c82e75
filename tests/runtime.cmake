# Tests of runtime/ and of the GPU stages in reconstruction/: CPU references against the GPU
# path on the same input. GPU tests skip (with the reason) where there is no Vulkan device.
stickbend_add_test(runtime_test
  SOURCES runtime_test.cpp
  LIBS stickbend_gpu_runtime stickbend_test_shaders
  LABELS gpu runtime)

stickbend_add_test(reduction_test
  SOURCES reduction_test.cpp
  LIBS stickbend_reconstruction
  LABELS gpu reconstruction)

stickbend_add_test(nearest_vertex_test
  SOURCES nearest_vertex_test.cpp
  LIBS stickbend_reconstruction
  LABELS gpu reconstruction)

# app/devices_command.cpp is compiled in here too, so the test does not depend on the app target.
stickbend_add_test(runtime_devices_command_test
  SOURCES runtime_devices_command_test.cpp ${PROJECT_SOURCE_DIR}/app/devices_command.cpp
  LIBS stickbend_gpu_runtime CLI11::CLI11
  LABELS gpu runtime)
