#include <limits>
#include <stdexcept>

#include "compute_shaders/surface_correspondence.h"
#include "embedded_shaders.h"
#include "reconstruction/internal.h"
#include "reconstruction/surface.h"
#include "runtime/batch.h"

namespace sb {

using detail::Clock;
using detail::ms_since;

namespace {

CorrespondencePush correspondence_push(const RigidPose& pose, std::size_t points, std::size_t vertices) {
  const RigidPose inv = pose.inverse();
  const auto f = [](double x) { return static_cast<float>(x); };
  CorrespondencePush p{};
  p.r00 = f(inv.rotation(0, 0)); p.r01 = f(inv.rotation(0, 1)); p.r02 = f(inv.rotation(0, 2));
  p.r10 = f(inv.rotation(1, 0)); p.r11 = f(inv.rotation(1, 1)); p.r12 = f(inv.rotation(1, 2));
  p.r20 = f(inv.rotation(2, 0)); p.r21 = f(inv.rotation(2, 1)); p.r22 = f(inv.rotation(2, 2));
  p.t0 = f(inv.translation.x()); p.t1 = f(inv.translation.y()); p.t2 = f(inv.translation.z());
  p.point_count = static_cast<std::uint32_t>(points);
  p.vertex_count = static_cast<std::uint32_t>(vertices);
  return p;
}

}  // namespace

namespace detail {

std::vector<float> to_vec4s(const std::vector<Vec3>& positions) {
  std::vector<float> out(positions.size() * 4, 0.0f);
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (int k = 0; k < 3; ++k) out[4 * i + static_cast<std::size_t>(k)] = static_cast<float>(positions[i][k]);
  return out;
}

}  // namespace detail

GpuSurfaceCorrespondence::GpuSurfaceCorrespondence(gpu::Context& context, std::uint32_t workgroup_size)
    : context_(context),
      pipeline_(context, {shaders::surface_correspondence(), 7, sizeof(CorrespondencePush), workgroup_size}) {}

void GpuSurfaceCorrespondence::set_surface(const TriangleMesh& surface) {
  SurfaceModel m = SurfaceModel::from_mesh(surface);
  if (m.vertices.empty() || m.triangles.empty()) throw std::invalid_argument("gpu correspondence: empty surface");
  const std::vector<float> v = detail::to_vec4s(m.vertices);
  std::vector<std::uint32_t> t(m.triangles.size() * 4, 0u);
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) t[4 * i + k] = static_cast<std::uint32_t>(m.triangles[i][k]);
  gpu::ensure_capacity(context_, vertices_, v.size() * sizeof(float)).upload<float>(v);
  gpu::ensure_capacity(context_, triangles_, t.size() * sizeof(std::uint32_t)).upload<std::uint32_t>(t);
  gpu::ensure_capacity(context_, ring_offsets_, m.ring_offsets.size() * 4).upload<std::uint32_t>(m.ring_offsets);
  gpu::ensure_capacity(context_, ring_triangles_, m.ring_triangles.size() * 4).upload<std::uint32_t>(m.ring_triangles);
  model_ = std::move(m);
}

void GpuSurfaceCorrespondence::upload_points(const std::vector<Vec3>& points) {
  if (points.size() >= std::numeric_limits<std::int32_t>::max())
    throw std::invalid_argument("gpu correspondence: too many points");
  const std::vector<float> p = detail::to_vec4s(points);
  gpu::ensure_capacity(context_, points_, std::max<std::size_t>(p.size(), 4) * sizeof(float)).upload<float>(p);
  gpu::ensure_capacity(context_, picked_, std::max<std::size_t>(points.size(), 1) * sizeof(std::uint32_t));
  gpu::ensure_capacity(context_, nearest_, std::max<std::size_t>(points.size(), 1) * 4 * sizeof(std::uint32_t));
  points_host_ = points;
}

void GpuSurfaceCorrespondence::correspond_uploaded(const RigidPose& pose, std::vector<SurfacePoint>& out,
                                                   double& gpu_ms) {
  if (model_.vertices.empty()) throw std::logic_error("GpuSurfaceCorrespondence: set_surface first");
  out.assign(points_host_.size(), SurfacePoint{});
  if (points_host_.empty()) return;
  const CorrespondencePush push = correspondence_push(pose, points_host_.size(), model_.vertices.size());
  const gpu::BatchTimings timings =
      gpu::Batch(context_)
          .dispatch_1d(pipeline_,
                       {*points_, *vertices_, *triangles_, *ring_offsets_, *ring_triangles_, *picked_, *nearest_}, push,
                       push.point_count, "surface_correspondence")
          .submit();
  if (timings.gpu_timestamps) gpu_ms += timings.total_gpu_ms();
  const std::vector<std::uint32_t> picked = picked_->download<std::uint32_t>(points_host_.size());
  const std::vector<std::uint32_t> nearest = nearest_->download<std::uint32_t>(4 * points_host_.size());
  const RigidPose to_template = pose.inverse();
  for (std::size_t i = 0; i < points_host_.size(); ++i) {
    const Vec3 p = to_template.apply(points_host_[i]);
    const std::uint32_t triangle = picked[i] & ~CORRESPONDENCE_NEAR_TIE;
    if (picked[i] & CORRESPONDENCE_NEAR_TIE)
      out[i] = closest_on_rings(model_, std::span(nearest).subspan(4 * i, CORRESPONDENCE_NEAREST), p);
    else if (triangle < model_.triangles.size())
      out[i] = point_on_triangle(model_, static_cast<std::int32_t>(triangle), p);
    else
      out[i].distance = std::numeric_limits<double>::infinity();  // no triangle (a degenerate surface)
  }
}

CorrespondenceResult GpuSurfaceCorrespondence::run(const std::vector<Vec3>& points, const RigidPose& pose) {
  const auto start = Clock::now();
  if (model_.vertices.empty()) throw std::logic_error("GpuSurfaceCorrespondence: set_surface first");
  CorrespondenceResult result;
  if (points.empty()) return result;
  upload_points(points);
  double gpu_ms = 0;
  correspond_uploaded(pose, result.closest, gpu_ms);
  if (gpu_ms > 0) result.gpu_ms = gpu_ms;
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
