# Kernels for the runtime tests (push constants, chained dispatches, grid split).
stickbend_embed_shaders(TARGET stickbend_test_shaders INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/..
  SHADERS
    test_affine.comp
    test_count_writes.comp)
target_include_directories(stickbend_test_shaders PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
