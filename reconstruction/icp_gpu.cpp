#include "compute_shaders/reduce_columns.h"
#include "embedded_shaders.h"
#include "reconstruction/icp.h"
#include "reconstruction/surface_gpu_internal.h"
#include "runtime/batch.h"

namespace sb {

GpuIcp::GpuIcp(gpu::Context& context, IcpOptions options, std::uint32_t workgroup_size)
    : IcpStage(options),
      correspondence_(context, workgroup_size),
      reduce_(context, {shaders::reduce_columns(), 2, sizeof(ReduceColumnsPush), 256}) {}

void GpuIcp::set_surface(const TriangleMesh& surface) { correspondence_.set_surface(surface); }

void GpuIcp::begin(const std::vector<Vec3>& cloud) {
  correspondence_.upload_points(cloud);
  points_ = cloud.size();
  const std::size_t wg = reduce_.workgroup_size();
  const std::size_t groups = (points_ + wg - 1) / wg;
  gpu::ensure_capacity(correspondence_.context(), partials_[0], ICP_COLUMNS * groups * sizeof(float));
  gpu::ensure_capacity(correspondence_.context(), partials_[1], ICP_COLUMNS * ((groups + wg - 1) / wg) * sizeof(float));
}

IcpSums GpuIcp::accumulate(const RigidPose& pose, const Vec3& centre, double& gpu_ms) {
  GpuSurfaceCorrespondence& c = correspondence_;
  const CorrespondencePush push =
      detail::correspondence_push(pose, centre, points_, c.vertex_count_, options().max_distance, true);
  gpu::Batch batch(c.context());
  batch.dispatch_1d(c.pipeline_,
                    {*c.points_, *c.vertices_, *c.triangles_, *c.ring_offsets_, *c.ring_triangles_, *c.result_,
                     *c.contributions_},
                    push, push.point_count, "icp correspondences");
  // Fixed-order column sums: every column reduced by the same tree as CpuFixedOrderSum.
  const std::uint32_t wg = reduce_.workgroup_size();
  gpu::Buffer* source = &*c.contributions_;
  gpu::Buffer* target = nullptr;
  auto count = static_cast<std::uint32_t>(points_);
  std::uint32_t in_stride = count;
  int pass = 0;
  do {
    const std::uint32_t groups = (count + wg - 1) / wg;
    target = &*partials_[pass % 2];
    const ReduceColumnsPush rp{count, ICP_COLUMNS, in_stride, groups, groups};
    batch.dispatch_1d(reduce_, {*source, *target}, rp, ICP_COLUMNS * groups * wg, "icp reduce");
    count = groups;
    in_stride = groups;
    source = target;
    ++pass;
  } while (count > 1);
  const gpu::BatchTimings timings = batch.submit();
  if (timings.gpu_timestamps) gpu_ms += timings.total_gpu_ms();
  const std::vector<float> sums = target->download<float>(ICP_COLUMNS);
  IcpSums s;
  int column = 0;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b) {
      s.JtJ(a, b) = s.JtJ(b, a) = sums[static_cast<std::size_t>(column++)];
    }
  for (int a = 0; a < 6; ++a) s.Jtr(a) = sums[static_cast<std::size_t>(21 + a)];
  s.weight = sums[27];
  s.inliers = sums[28];
  s.inlier_squared = sums[29];
  return s;
}

}  // namespace sb
