// For every cloud point, its nearest template vertex: the seed of later pruning and ICP.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "geometry/types.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

struct NearestVertex {
  std::int32_t index = -1;  // -1 when the template has no vertices
  float squared_distance = std::numeric_limits<float>::infinity();  // m^2
};

struct NearestVertexResult {
  std::vector<NearestVertex> nearest;  // one per point
  double wall_ms = 0.0;                // the whole call, transfers included
  std::optional<double> gpu_ms;        // the dispatch, from timestamps (GPU path with timestamps)
};

class NearestVertexStage {
 public:
  virtual ~NearestVertexStage() = default;
  virtual NearestVertexResult run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) = 0;
};

// Exact nearest neighbour in double through a nanoflann k-d tree; among exact ties, any one.
class CpuNearestVertex final : public NearestVertexStage {
 public:
  NearestVertexResult run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) override;
};

struct GpuNearestVertexOptions {
  std::uint32_t workgroup_size = 64;  // also the number of vertices per shared-memory tile
};

// Brute force in float over all vertices, ties to the smallest index. Builds its pipeline once
// and reuses its buffers across frames.
class GpuNearestVertex final : public NearestVertexStage {
 public:
  explicit GpuNearestVertex(gpu::Context& context, GpuNearestVertexOptions options = {});
  NearestVertexResult run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) override;

 private:
  gpu::Context& context_;
  gpu::ComputePipeline pipeline_;
  std::optional<gpu::Buffer> points_;
  std::optional<gpu::Buffer> vertices_;
  std::optional<gpu::Buffer> result_;
};

}  // namespace sb
