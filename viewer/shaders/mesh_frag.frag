#version 450
#extension GL_GOOGLE_include_directive : require
#include "mesh_interface.h"

layout(location = 0) in vec3 in_normal;
layout(location = 1) in vec3 in_colour;

layout(location = 0) out vec4 out_colour;

void main() {
  // Overlays (ghost lines, cloud points) come with a zero normal and are drawn unlit.
  if (dot(in_normal, in_normal) < 0.25) {
    out_colour = vec4(in_colour, 1.0);
    return;
  }
  // Two-sided headlight: the mesh is drawn without culling, and a dark floor keeps the far side
  // of the stick distinguishable from the background.
  float lambert = abs(dot(normalize(in_normal), pc.light_direction.xyz));
  out_colour = vec4(in_colour * (0.35 + 0.65 * lambert), 1.0);
}
