// How host data is laid out in the GPU stages' buffers (std430), for the stages here and in
// pipeline/ that fill or read them.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "geometry/types.h"

namespace sb::detail {

// std430 vec4 per position (xyz, w unused): vec3 arrays would have the same 16-byte stride.
std::vector<float> to_vec4s(const std::vector<Vec3>& positions);
// The same in double (dvec4).
std::vector<double> to_dvec4s(const std::vector<Vec3>& positions);
// dvec4s read back: the xyz of each.
std::vector<Vec3> from_dvec4s(std::span<const double> values);
// A pose as compute_shaders/surface_search.h's POSE_DOUBLES: R row-major, then t.
std::vector<double> pose_doubles(const RigidPose& pose);
// The pose laid out so, from values[first] on.
RigidPose pose_from_doubles(const std::vector<double>& values, std::size_t first);

}  // namespace sb::detail
