# Production kernels, compiled to SPIR-V at build time and embedded in stickbend_shaders.
# The *.h files next to them declare bindings and push constants for GLSL and C++ alike.
stickbend_embed_shaders(TARGET stickbend_shaders INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  SHADERS
    motion_mask.comp
    motion_mask_bits.comp
    surface_correspondence.comp
    medial_sample.comp
    medial_slice.comp
    medial_curve_input.comp
    icp.comp
    icp_update.comp
    bend_grid.comp
    bend_search.comp
    bend_search_fit.comp
    bend_shape.comp
    curve_ransac.comp
    curve_ransac_draw.comp
    curve_ransac_select.comp
    fem_rotations.comp
    fem_preconditioner.comp
    fem_tet_forces.comp
    fem_vertex.comp
    fem_coarse.comp
    fem_reduce.comp
    fem_positions.comp
    shaft_offsets.comp
    sgm_image.comp
    sgm_aggregate.comp
    sgm_disparity.comp
    sgm_cloud.comp
    sgm_resident.comp)
target_include_directories(stickbend_shaders PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# Kernels that only the runtime tests dispatch; a separate library so the app does not carry them.
add_subdirectory(testing)
