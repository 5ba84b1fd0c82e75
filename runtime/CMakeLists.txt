# sb::gpu, a small Vulkan compute runtime. Vulkan stays in the .cpp files (public headers are
# Vulkan-free) and libvulkan is loaded at run time by vulkan_raii's dynamic loader, so programs
# linking this start and run their CPU paths on machines without any Vulkan installed.
add_library(stickbend_gpu_runtime STATIC
  context.cpp
  buffer.cpp
  memory_arena.cpp
  pipeline.cpp
  batch.cpp)
target_include_directories(stickbend_gpu_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_gpu_runtime PRIVATE Vulkan::Headers ${CMAKE_DL_LIBS} stickbend_warnings)
