#version 450
#extension GL_GOOGLE_include_directive : require
#include "mesh_interface.h"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_colour;

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec3 out_colour;

void main() {
  gl_Position = pc.view_projection * vec4(in_position, 1.0);
  gl_PointSize = pc.light_direction.w;  // read by the point pipeline only
  out_normal = in_normal;
  out_colour = in_colour;
}
