#include <limits>
#include <stdexcept>

#include "compute_shaders/surface_correspondence.h"
#include "embedded_shaders.h"
#include "geometry/stats.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/internal.h"
#include "reconstruction/surface_correspondence.h"
#include "runtime/batch.h"
#include "runtime/context.h"

namespace sb {

using detail::Clock;

namespace detail {

std::vector<float> to_vec4s(const std::vector<Vec3>& positions) {
  std::vector<float> out(positions.size() * 4, 0.0f);
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (int k = 0; k < 3; ++k) out[4 * i + static_cast<std::size_t>(k)] = static_cast<float>(positions[i][k]);
  return out;
}

std::vector<double> to_dvec4s(const std::vector<Vec3>& positions) {
  std::vector<double> out(positions.size() * 4, 0.0);
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (int k = 0; k < 3; ++k) out[4 * i + static_cast<std::size_t>(k)] = positions[i][k];
  return out;
}

std::vector<Vec3> from_dvec4s(std::span<const double> values) {
  std::vector<Vec3> out;
  out.reserve(values.size() / 4);
  for (std::size_t i = 0; i + 3 < values.size(); i += 4) out.emplace_back(values[i], values[i + 1], values[i + 2]);
  return out;
}

std::vector<double> pose_doubles(const RigidPose& pose) {
  std::vector<double> out(POSE_DOUBLES);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(3 * r + c)] = pose.rotation(r, c);
  for (int k = 0; k < 3; ++k) out[9 + static_cast<std::size_t>(k)] = pose.translation[k];
  return out;
}

RigidPose pose_from_doubles(const std::vector<double>& values, std::size_t first) {
  RigidPose pose;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) pose.rotation(r, c) = values[first + static_cast<std::size_t>(3 * r + c)];
  for (int k = 0; k < 3; ++k) pose.translation[k] = values[first + 9 + static_cast<std::size_t>(k)];
  return pose;
}

void require_float64(const gpu::Context& context, const char* stage) {
  if (!context.device().shader_float64)
    throw std::runtime_error(std::string(stage) + " on the GPU needs doubles in shaders (shaderFloat64), which '" +
                             context.device_name() + "' lacks: run with --backend cpu");
}

}  // namespace detail

GpuSurface::GpuSurface(gpu::Context& context) : context_(context) {
  detail::require_float64(context, "the surface correspondence");
}

void GpuSurface::set(const TriangleMesh& surface) {
  set_topology(surface);
  positions_ = detail::to_dvec4s(surface.vertices);
  positions_pending_ = true;
}

void GpuSurface::set_topology(const TriangleMesh& surface) {
  if (surface.vertices.empty() || surface.triangles.empty()) throw std::invalid_argument("gpu surface: empty surface");
  if (surface.vertices.size() >= std::numeric_limits<std::int32_t>::max())
    throw std::invalid_argument("gpu surface: too many vertices");
  if (surface.triangles != topology_ || surface.vertices.size() != vertex_count_) {
    const SurfaceModel m = SurfaceModel::from_mesh(surface);
    std::vector<std::uint32_t> t(m.triangles.size() * 4, 0u);
    for (std::size_t i = 0; i < m.triangles.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) t[4 * i + k] = static_cast<std::uint32_t>(m.triangles[i][k]);
    gpu::ensure_capacity(context_, triangles_, t.size() * sizeof(std::uint32_t)).upload<std::uint32_t>(t);
    gpu::ensure_capacity(context_, ring_offsets_, m.ring_offsets.size() * 4).upload<std::uint32_t>(m.ring_offsets);
    gpu::ensure_capacity(context_, ring_triangles_, m.ring_triangles.size() * 4).upload<std::uint32_t>(m.ring_triangles);
    gpu::ensure_capacity(context_, vertices_, m.vertices.size() * 4 * sizeof(double));
    topology_ = surface.triangles;
    vertex_count_ = surface.vertices.size();
  }
  positions_pending_ = false;
}

void GpuSurface::upload_positions(gpu::Batch& batch) {
  if (vertex_count_ == 0) throw std::logic_error("GpuSurface: set a surface first");
  if (!positions_pending_) return;
  batch.upload<double>(*vertices_, positions_);
  positions_pending_ = false;
}

GpuSurfaceCorrespondence::GpuSurfaceCorrespondence(gpu::Context& context, std::uint32_t workgroup_size)
    : context_(context),
      pipeline_(context, {shaders::surface_correspondence(), 7, sizeof(CorrespondencePush), workgroup_size}),
      surface_(context) {}

GpuSurfaceCorrespondence::Recorded GpuSurfaceCorrespondence::record(gpu::Batch& batch, const std::vector<Vec3>& points, const RigidPose& pose,
                                              DeviceCloud* resident) {
  if (surface_.vertex_count() == 0) throw std::logic_error("GpuSurfaceCorrespondence: set_surface first");
  if (points.size() >= std::numeric_limits<std::int32_t>::max() / 2)
    throw std::invalid_argument("gpu correspondence: too many points");
  if (resident && resident->size() != points.size())
    throw std::logic_error("GpuSurfaceCorrespondence: the resident cloud is another cloud");
  const std::vector<double> pose_data = detail::pose_doubles(pose);
  gpu::Buffer& point_buffer =
      resident ? resident->buffer() : gpu::ensure_capacity(context_, points_, 4 * points.size() * sizeof(double));
  gpu::Buffer& pose_buffer = gpu::ensure_capacity(context_, pose_, pose_data.size() * sizeof(double));
  gpu::Buffer& closest_buffer = gpu::ensure_capacity(context_, closest_, 8 * points.size() * sizeof(double));
  const CorrespondencePush push{static_cast<std::uint32_t>(points.size()),
                                static_cast<std::uint32_t>(surface_.vertex_count())};
  surface_.upload_positions(batch);
  if (resident)
    resident->upload(batch);
  else
    batch.upload<double>(point_buffer, detail::to_dvec4s(points));
  batch.upload<double>(pose_buffer, pose_data)
      .dispatch_1d(pipeline_,
                   {point_buffer, surface_.vertices(), surface_.triangles(), surface_.ring_offsets(),
                    surface_.ring_triangles(), pose_buffer, closest_buffer},
                   push, push.point_count, "surface_correspondence");
  return {point_buffer, closest_buffer};
}

CorrespondenceResult GpuSurfaceCorrespondence::run(const std::vector<Vec3>& points, const RigidPose& pose,
                                                   DeviceCloud* resident, double) {
  const auto start = Clock::now();
  CorrespondenceResult result;
  if (points.empty()) return result;
  std::vector<double> closest(8 * points.size());
  gpu::Batch batch(context_);
  const gpu::BatchTimings timings = batch.download(record(batch, points, pose, resident).closest, closest).submit();
  result.closest.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double* c = &closest[8 * i];
    SurfacePoint& q = result.closest[i];
    q.point = {c[0], c[1], c[2]};
    q.distance = c[3];
    q.normal = {c[4], c[5], c[6]};
    q.triangle = static_cast<std::int32_t>(c[7]);
    if (q.triangle < 0) q.distance = std::numeric_limits<double>::infinity();
  }
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
