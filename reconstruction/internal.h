// Helpers shared by the stage implementations in this folder; not part of the public API.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "geometry/types.h"
#include "reconstruction/device_layout.h"
#include "reconstruction/icp.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction/motion_mask.h"

namespace sb::gpu {
class Context;
}

namespace sb::detail {

// What the stages time with (sb::ms_since in geometry/stats.h measures from its time points).
using Clock = std::chrono::steady_clock;

// Throws std::runtime_error naming `stage` where the device lacks shaderFloat64.
void require_float64(const gpu::Context& context, const char* stage);

// Empty when the pair is usable, else the reason.
std::string check_motion_inputs(const cv::Mat& previous, const cv::Mat& current);
// Counts moving pixels and sets ok/failure.
void finish_motion_result(MotionMaskResult& result, const MotionMaskOptions& options);

// Around the iterations of CpuIcp and GpuIcp. What they start from: the cloud's finite
// points, and the result so far (at the initial pose; failed where the points are too few).
struct IcpStart {
  std::vector<Vec3> cloud;
  IcpResult result;
};
IcpStart icp_start(const std::vector<Vec3>& input, const RigidPose& initial, const IcpOptions& options,
                   Clock::time_point start);
// `result` failed for `why` ("icp: " added), back at the initial pose.
IcpResult icp_failed(IcpResult result, const RigidPose& initial, const std::string& why, Clock::time_point start);
// `result` (pose, iterations, points set) finished from the sums at its final pose: fitness,
// RMSE, and the failure where the fitness is below the options' minimum.
IcpResult icp_finished(IcpResult result, const IcpSums& final_sums, const IcpOptions& options,
                       const RigidPose& initial, Clock::time_point start);

// The slices of the medial axis: [s0, s1) of the shaft cut into `count` of options.slice_length
// (the last one shorter); failure where the shaft is shorter than its margins.
struct SliceRange {
  double s0 = 0, s1 = 0, length = 0;
  std::size_t count = 0;
  std::string failure;
  double centre(std::size_t k) const { return s0 + (static_cast<double>(k) + 0.5) * length; }
};
SliceRange slice_range(double shaft_length, const MedialAxisOptions& options);

}  // namespace sb::detail
