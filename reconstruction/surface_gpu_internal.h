// Shared by surface_gpu.cpp and icp_gpu.cpp: the correspondence shader's push constants.
#pragma once

#include <vector>

#include "compute_shaders/surface_correspondence.h"
#include "geometry/types.h"

namespace sb::detail {

CorrespondencePush correspondence_push(const RigidPose& pose, const Vec3& centre, std::size_t points,
                                       std::size_t vertices, double max_distance, bool contributions);
std::vector<float> to_vec4s(const std::vector<Vec3>& positions);

}  // namespace sb::detail
