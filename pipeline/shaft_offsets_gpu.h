// swing_rotations, then deformed_offsets (pipeline/shaft_offsets.h), on the device, of a shape
// that lies there: the next pass's pruning and medial axis then follow the bend step in its
// submission (compute_shaders/shaft_offsets.h).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/types.h"
#include "pipeline/shaft_offsets.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

namespace gpu {
class Batch;
class Context;
}  // namespace gpu

class GpuShaftOffsets {
 public:
  // The rest mesh (its first vertices the surface's, as the template's are), the surface's
  // axial frame, the shaft axis, the constraint line's vertices and the vertices that set the
  // roll (swing_rotations' roll_vertices), uploaded once.
  GpuShaftOffsets(gpu::Context& context, const TetMesh& rest, const AxialFrame& frame, const Vec3& axis_direction,
                  const std::vector<std::int32_t>& line_vertices, const std::vector<std::int32_t>& roll_vertices);

  // Into `batch`: the offsets of `positions` (dvec4 per rest vertex) into `offsets` (dvec4 per
  // surface vertex: the offset, then the axial s), and the line's offsets and the status back.
  void record(gpu::Batch& batch, gpu::Buffer& positions, gpu::Buffer& offsets);
  // Once that batch ran: per surface vertex, the offset on the constraint line and zero off it
  // (what stick_targets reads); nullopt where the device left a polar factor or a swing to the
  // host (the reference's SVD cases).
  std::optional<std::vector<Vec3>> line_offsets() const;

  // A submission of its own (tests, compare): every surface vertex's offset, or nullopt as above.
  std::optional<std::vector<Vec3>> run(const std::vector<Vec3>& positions);

 private:
  gpu::Context& context_;
  std::size_t vertex_count_, surface_count_, tet_count_;
  std::vector<std::int32_t> line_vertices_;
  std::size_t roll_count_;
  gpu::ComputePipeline kernel_;
  gpu::Buffer rest_, tets_, tet_inverse_, vertex_tets_, frame_, parameters_, line_, line_offsets_, status_, roll_;
  std::vector<double> line_read_;
  std::vector<std::uint32_t> status_read_;
};

}  // namespace sb
