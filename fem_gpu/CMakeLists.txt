# CPU reference of the bend step (co-rotational linear FEM) and its helpers.
add_library(stickbend_fem corotational.cpp box_mesh.cpp stick_constraints.cpp)
target_include_directories(stickbend_fem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stickbend_fem PUBLIC stickbend_geometry Eigen3::Eigen PRIVATE stickbend_warnings)

# CalculiX cross-check (runs the external ccx program); tests and benchmarks only.
add_library(stickbend_fem_calculix calculix.cpp)
target_link_libraries(stickbend_fem_calculix PUBLIC stickbend_fem PRIVATE stickbend_warnings)

# The GPU solver (Vulkan compute through sb::gpu; no Vulkan headers here).
add_library(stickbend_fem_gpu corotational_gpu.cpp coarse_level.cpp)
target_link_libraries(stickbend_fem_gpu PUBLIC stickbend_fem stickbend_gpu_runtime PRIVATE stickbend_shaders stickbend_warnings)

# Synthetic bend-step inputs on the stick template (tests and benchmarks only).
add_library(stickbend_fem_synthetic synthetic_frames.cpp)
target_link_libraries(stickbend_fem_synthetic PUBLIC stickbend_fem stickbend_template PRIVATE stickbend_synth stickbend_warnings)
