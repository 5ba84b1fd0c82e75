#include <cstring>
#include <limits>
#include <stdexcept>

#include "compute_shaders/surface_correspondence.h"
#include "embedded_shaders.h"
#include "reconstruction/internal.h"
#include "reconstruction/surface.h"
#include "reconstruction/surface_gpu_internal.h"
#include "runtime/batch.h"

namespace sb {

using detail::Clock;
using detail::ms_since;

namespace detail {

CorrespondencePush correspondence_push(const RigidPose& pose, const Vec3& centre, std::size_t points,
                                       std::size_t vertices, double max_distance, bool contributions) {
  const RigidPose inv = pose.inverse();
  const auto f = [](double x) { return static_cast<float>(x); };
  CorrespondencePush p{};
  p.r00 = f(inv.rotation(0, 0)); p.r01 = f(inv.rotation(0, 1)); p.r02 = f(inv.rotation(0, 2));
  p.r10 = f(inv.rotation(1, 0)); p.r11 = f(inv.rotation(1, 1)); p.r12 = f(inv.rotation(1, 2));
  p.r20 = f(inv.rotation(2, 0)); p.r21 = f(inv.rotation(2, 1)); p.r22 = f(inv.rotation(2, 2));
  p.t0 = f(inv.translation.x()); p.t1 = f(inv.translation.y()); p.t2 = f(inv.translation.z());
  p.c0 = f(centre.x()); p.c1 = f(centre.y()); p.c2 = f(centre.z());
  p.point_count = static_cast<std::uint32_t>(points);
  p.vertex_count = static_cast<std::uint32_t>(vertices);
  p.max_distance = f(max_distance);
  p.write_contributions = contributions ? 1u : 0u;
  return p;
}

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
  const SurfaceModel m = SurfaceModel::from_mesh(surface);
  if (m.vertices.empty() || m.triangles.empty()) throw std::invalid_argument("gpu correspondence: empty surface");
  const std::vector<float> v = detail::to_vec4s(m.vertices);
  std::vector<std::uint32_t> t(m.triangles.size() * 4, 0u);
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) t[4 * i + k] = static_cast<std::uint32_t>(m.triangles[i][k]);
  gpu::ensure_capacity(context_, vertices_, v.size() * sizeof(float)).upload<float>(v);
  gpu::ensure_capacity(context_, triangles_, t.size() * sizeof(std::uint32_t)).upload<std::uint32_t>(t);
  gpu::ensure_capacity(context_, ring_offsets_, m.ring_offsets.size() * 4).upload<std::uint32_t>(m.ring_offsets);
  gpu::ensure_capacity(context_, ring_triangles_, m.ring_triangles.size() * 4).upload<std::uint32_t>(m.ring_triangles);
  vertex_count_ = m.vertices.size();
}

void GpuSurfaceCorrespondence::upload_points(const std::vector<Vec3>& points) {
  if (points.size() >= std::numeric_limits<std::int32_t>::max() / ICP_COLUMNS)
    throw std::invalid_argument("gpu correspondence: too many points");
  const std::vector<float> p = detail::to_vec4s(points);
  gpu::ensure_capacity(context_, points_, std::max<std::size_t>(p.size(), 4) * sizeof(float)).upload<float>(p);
  gpu::ensure_capacity(context_, result_, std::max<std::size_t>(points.size(), 1) * 8 * sizeof(float));
  gpu::ensure_capacity(context_, contributions_, std::max<std::size_t>(points.size(), 1) * ICP_COLUMNS * sizeof(float));
  point_count_ = points.size();
}

CorrespondenceResult GpuSurfaceCorrespondence::run(const std::vector<Vec3>& points, const RigidPose& pose) {
  const auto start = Clock::now();
  if (vertex_count_ == 0) throw std::logic_error("GpuSurfaceCorrespondence: set_surface first");
  CorrespondenceResult result;
  if (points.empty()) return result;
  upload_points(points);
  const CorrespondencePush push =
      detail::correspondence_push(pose, Vec3::Zero(), points.size(), vertex_count_, 1.0, false);
  const gpu::BatchTimings timings =
      gpu::Batch(context_)
          .dispatch_1d(pipeline_,
                       {*points_, *vertices_, *triangles_, *ring_offsets_, *ring_triangles_, *result_, *contributions_},
                       push, push.point_count, "surface_correspondence")
          .submit();
  const std::vector<float> raw = result_->download<float>(points.size() * 8);
  result.closest.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float* r = &raw[8 * i];
    SurfacePoint& s = result.closest[i];
    s.point = Vec3(r[0], r[1], r[2]);
    s.distance = r[3];
    s.normal = Vec3(r[4], r[5], r[6]);
    std::uint32_t tri = 0;
    std::memcpy(&tri, &r[7], sizeof tri);
    s.triangle = tri == 0xffffffffu ? -1 : static_cast<std::int32_t>(tri);
  }
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
