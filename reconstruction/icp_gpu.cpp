#include <cmath>
#include <limits>
#include <stdexcept>

#include "compute_shaders/icp.h"
#include "embedded_shaders.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/icp.h"
#include "reconstruction/internal.h"
#include "runtime/batch.h"

namespace sb {

using detail::Clock;

GpuIcp::GpuIcp(gpu::Context& context, IcpOptions options)
    : IcpStage(options),
      context_(context),
      terms_(context, {shaders::icp(), 7, sizeof(IcpPush), ICP_WORKGROUP}),
      update_(context, {shaders::icp_update(), 2, sizeof(IcpPush), ICP_WORKGROUP}),
      surface_(context) {}

IcpResult GpuIcp::run(const std::vector<Vec3>& input, const RigidPose& initial, DeviceCloud* resident) {
  return run_followed(input, initial, resident, nullptr);
}

IcpResult GpuIcp::run_followed(const std::vector<Vec3>& input, const RigidPose& initial, DeviceCloud* resident,
                               IcpFollower* follower) {
  gpu::Batch batch(context_);
  Recorded recorded = record(batch, input, initial, resident, follower);
  if (!recorded.recorded) return recorded.result;
  const gpu::BatchTimings timings = batch.submit();
  return finish(recorded, timings, follower);
}

GpuIcp::Recorded GpuIcp::record(gpu::Batch& batch, const std::vector<Vec3>& input, const RigidPose& initial,
                                DeviceCloud* resident, IcpFollower* follower) {
  Recorded recorded;
  recorded.start = Clock::now();
  recorded.initial = initial;
  detail::IcpStart started = detail::icp_start(input, initial, options(), recorded.start);
  recorded.result = std::move(started.result);
  if (!recorded.result.failure.empty()) return recorded;
  const std::vector<Vec3>& cloud = started.cloud;
  if (surface_.vertex_count() == 0) throw std::logic_error("GpuIcp: set_surface first");
  const IcpOptions& o = options();
  if (cloud.size() >= std::numeric_limits<std::int32_t>::max() / 2) throw std::invalid_argument("gpu icp: too many points");

  // The resident copy holds every input point: it is this cloud only where none was left out.
  if (resident && resident->size() != input.size()) throw std::logic_error("GpuIcp: the resident cloud is another cloud");
  const bool bind_resident = resident && cloud.size() == input.size();
  std::vector<double>& state = recorded.state;
  state.assign(ICP_STATE_DOUBLES, 0.0);
  const std::vector<double> pose = detail::pose_doubles(initial);
  std::copy(pose.begin(), pose.end(), state.begin() + ICP_STATE_POSE);
  state[ICP_STATE_STATUS] = ICP_RUNNING;
  state[ICP_STATE_MAX_DISTANCE] = o.max_distance;
  state[ICP_STATE_TRANSLATION_TOLERANCE] = o.translation_tolerance;
  state[ICP_STATE_ROTATION_TOLERANCE] = o.rotation_tolerance;
  const auto groups = static_cast<std::uint32_t>((cloud.size() + ICP_WORKGROUP - 1) / ICP_WORKGROUP);
  gpu::Buffer& point_buffer =
      bind_resident ? resident->buffer() : gpu::ensure_capacity(context_, points_, 4 * cloud.size() * sizeof(double));
  gpu::Buffer& state_buffer = gpu::ensure_capacity(context_, state_, state.size() * sizeof(double));
  gpu::Buffer& partial_buffer = gpu::ensure_capacity(context_, partials_, std::size_t{groups} * ICP_TERMS * sizeof(double));

  // Every iteration recorded; those after convergence (or a failure) leave the state as it is.
  surface_.upload_positions(batch);
  if (bind_resident)
    resident->upload(batch);
  else
    batch.upload<double>(point_buffer, detail::to_dvec4s(cloud));
  batch.upload<double>(state_buffer, state);
  const auto step = [&](std::uint32_t mode, const char* label) {
    const IcpPush push{static_cast<std::uint32_t>(cloud.size()), static_cast<std::uint32_t>(surface_.vertex_count()),
                       groups, mode};
    batch
        .dispatch_1d(terms_,
                     {point_buffer, surface_.vertices(), surface_.triangles(), surface_.ring_offsets(),
                      surface_.ring_triangles(), state_buffer, partial_buffer},
                     push, push.point_count, label)
        .dispatch_1d(update_, {state_buffer, partial_buffer}, push, ICP_WORKGROUP, label);
  };
  step(ICP_MODE_CENTRE, "icp_centre");
  for (int it = 0; it < o.max_iterations; ++it) step(ICP_MODE_ITERATE, "icp_iteration");
  step(ICP_MODE_FINAL, "icp_final");
  if (follower) follower->record_after_icp(batch, surface_, state_buffer, ICP_STATE_POSE);
  batch.download(state_buffer, state);
  recorded.recorded = true;
  return recorded;
}

IcpResult GpuIcp::finish(Recorded& recorded, const gpu::BatchTimings& timings, IcpFollower* follower) {
  if (!recorded.recorded) return recorded.result;
  IcpResult result = recorded.result;
  const std::vector<double>& state = recorded.state;
  result.gpu_ms = timings.gpu_ms_of("icp_");
  if (follower) follower->ran(timings);

  const RigidPose& initial = recorded.initial;
  result.iterations = static_cast<int>(state[ICP_STATE_ITERATIONS]);
  const auto status = static_cast<std::uint32_t>(state[ICP_STATE_STATUS]);
  if (status == ICP_FAILED_FEW_INLIERS)
    return detail::icp_failed(result, initial, "no correspondences within " + std::to_string(options().max_distance) + " m",
                              recorded.start);
  if (status == ICP_FAILED_DEGENERATE)
    return detail::icp_failed(result, initial, "degenerate normal equations", recorded.start);
  result.converged = status == ICP_CONVERGED;
  result.pose = detail::pose_from_doubles(state, ICP_STATE_POSE);
  IcpSums sums;
  sums.weight = state[ICP_STATE_SUMS + ICP_TERM_WEIGHT];
  sums.inliers = state[ICP_STATE_SUMS + ICP_TERM_INLIERS];
  sums.inlier_squared = state[ICP_STATE_SUMS + ICP_TERM_INLIER_SQUARED];
  return detail::icp_finished(result, sums, options(), initial, recorded.start);
}

}  // namespace sb

