#include <chrono>
#include <limits>
#include <stdexcept>

#include "embedded_shaders.h"
#include "compute_shaders/nearest_vertex.h"
#include "reconstruction/internal.h"
#include "reconstruction/nearest_vertex.h"
#include "runtime/batch.h"

namespace sb {
namespace {

std::uint32_t checked_count(std::size_t n) {
  if (n >= std::numeric_limits<std::int32_t>::max()) throw std::invalid_argument("nearest vertex: too many elements");
  return static_cast<std::uint32_t>(n);
}

}  // namespace

GpuNearestVertex::GpuNearestVertex(gpu::Context& context, GpuNearestVertexOptions options)
    : context_(context),
      pipeline_(context, {shaders::nearest_vertex(), 3, sizeof(NearestVertexPush), options.workgroup_size}) {}

NearestVertexResult GpuNearestVertex::run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) {
  const auto start = std::chrono::steady_clock::now();
  NearestVertexResult result;
  const NearestVertexPush push{checked_count(points.size()), checked_count(template_vertices.size())};
  result.nearest.resize(points.size());
  if (points.empty()) return result;
  static_assert(sizeof(NearestVertex) == 8, "matches the shader's {uint index; float squared_distance;}");

  const std::vector<float> point_data = detail::to_vec4s(points);
  const std::vector<float> vertex_data = detail::to_vec4s(template_vertices);
  gpu::Buffer& point_buffer = gpu::ensure_capacity(context_, points_, point_data.size() * sizeof(float));
  gpu::Buffer& vertex_buffer = gpu::ensure_capacity(context_, vertices_, vertex_data.size() * sizeof(float));
  gpu::Buffer& result_buffer = gpu::ensure_capacity(context_, result_, points.size() * sizeof(NearestVertex));
  point_buffer.upload<float>(point_data);
  vertex_buffer.upload<float>(vertex_data);

  const gpu::BatchTimings timings = gpu::Batch(context_)
                                        .dispatch_1d(pipeline_, {point_buffer, vertex_buffer, result_buffer}, push,
                                                     push.point_count, "nearest_vertex")
                                        .submit();
  // The shader's 0xffffffff "no vertex" reads as index -1.
  result_buffer.download(std::as_writable_bytes(std::span(result.nearest)));
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb
