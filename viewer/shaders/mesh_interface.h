// Shared by the mesh shaders and viewer/vulkan_device.cpp: the push constants of one draw.
// A mat4 is 16 floats column-major on both sides; vec4 keeps the light 16-byte aligned.
// One block for the three pipelines (triangles, ghost lines, cloud points).
#ifndef SB_VIEWER_MESH_INTERFACE_H
#define SB_VIEWER_MESH_INTERFACE_H

#ifdef __cplusplus
namespace sb::viewer {
struct MeshPushConstants {
  float view_projection[16];  // world -> clip, column-major
  float light_direction[4];   // world, towards the light (xyz); w: point size in pixels
};
static_assert(sizeof(MeshPushConstants) == 80, "matches the GLSL block");
}  // namespace sb::viewer
#else
layout(push_constant) uniform MeshPushConstants {
  mat4 view_projection;
  vec4 light_direction;
} pc;
#endif

#endif
