// Helpers shared by the stage implementations in this folder; not part of the public API.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "geometry/types.h"
#include "reconstruction/motion_mask.h"

namespace sb::detail {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// std430 vec4 per position (xyz, w unused): vec3 arrays would have the same 16-byte stride.
std::vector<float> to_vec4s(const std::vector<Vec3>& positions);

// Empty when the pair is usable, else the reason.
std::string check_motion_inputs(const cv::Mat& previous, const cv::Mat& current);
// Counts moving pixels and sets ok/failure.
void finish_motion_result(MotionMaskResult& result, const MotionMaskOptions& options);

}  // namespace sb::detail
