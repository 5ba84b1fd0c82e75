# Tests of runtime/ and of the GPU stages in reconstruction/: CPU references against the GPU
# path on the same input. GPU tests skip (with the reason) where there is no Vulkan device.
stickbend_add_test(runtime_test
  SOURCES runtime_test.cpp
  LIBS stickbend_gpu_runtime stickbend_test_shaders
  LABELS gpu runtime)

# app/devices_command.cpp is compiled in here too, so the test does not depend on the app target.
stickbend_add_test(runtime_devices_command_test
  SOURCES runtime_devices_command_test.cpp ${PROJECT_SOURCE_DIR}/app/devices_command.cpp
  LIBS stickbend_gpu_runtime CLI11::CLI11
  LABELS gpu runtime)

# A Vulkan layer of the tests' that counts submissions, waits and dispatches where they reach
# the driver, and the test of the frame counters against it.
add_library(stickbend_queue_counting_layer MODULE support/queue_counting_layer.cpp)
target_link_libraries(stickbend_queue_counting_layer PRIVATE Vulkan::Headers)
set(counting_layer_dir ${CMAKE_CURRENT_BINARY_DIR}/layers)
file(GENERATE OUTPUT ${counting_layer_dir}/queue_counting_layer.json INPUT support/queue_counting_layer.json.in)
stickbend_add_test(gpu_counters_test
  SOURCES gpu_counters_test.cpp
  LIBS stickbend_pipeline stickbend_synth ${CMAKE_DL_LIBS}
  LABELS gpu runtime)
add_dependencies(gpu_counters_test stickbend_queue_counting_layer)
target_compile_definitions(gpu_counters_test PRIVATE
  STICKBEND_COUNTING_LAYER_DIR="${counting_layer_dir}"
  STICKBEND_COUNTING_LAYER_LIBRARY="$<TARGET_FILE:stickbend_queue_counting_layer>")
