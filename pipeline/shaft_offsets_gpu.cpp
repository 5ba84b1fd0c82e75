#include "pipeline/shaft_offsets_gpu.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "compute_shaders/shaft_offsets.h"
#include "embedded_shaders.h"
#include "reconstruction/device_layout.h"
#include "runtime/batch.h"

namespace sb {

namespace {

std::size_t at_least_one(std::size_t n) { return std::max<std::size_t>(1, n); }

}  // namespace

GpuShaftOffsets::GpuShaftOffsets(gpu::Context& context, const TetMesh& rest, const AxialFrame& frame,
                                 const Vec3& axis_direction, const std::vector<std::int32_t>& line_vertices,
                                 const std::vector<std::int32_t>& roll_vertices)
    : context_(context),
      vertex_count_(rest.vertices.size()),
      surface_count_(frame.s.size()),
      tet_count_(rest.tets.size()),
      line_vertices_(line_vertices),
      roll_count_(roll_vertices.size()),
      kernel_(context, {shaders::shaft_offsets(), SHAFT_BINDING_COUNT, sizeof(ShaftOffsetsPush), SHAFT_WORKGROUP}),
      rest_(context, at_least_one(vertex_count_) * 4 * sizeof(double)),
      tets_(context, at_least_one(tet_count_) * 4 * sizeof(std::int32_t)),
      tet_inverse_(context, at_least_one(tet_count_) * 12 * sizeof(double)),
      vertex_tets_(context, (surface_count_ + 1 + 4 * tet_count_) * sizeof(std::uint32_t)),
      frame_(context, at_least_one(surface_count_) * 4 * sizeof(double)),
      parameters_(context, SHAFT_PARAMETER_DOUBLES * sizeof(double)),
      line_(context, at_least_one(line_vertices.size()) * sizeof(std::uint32_t)),
      line_offsets_(context, at_least_one(line_vertices.size()) * 4 * sizeof(double)),
      status_(context, sizeof(std::uint32_t)),
      roll_(context, at_least_one(roll_vertices.size()) * sizeof(std::uint32_t)),
      line_read_(4 * line_vertices.size()),
      status_read_(1) {
  if (surface_count_ == 0 || surface_count_ > vertex_count_ || frame.rest_offset.size() != surface_count_)
    throw std::invalid_argument("gpu shaft offsets: the axial frame is not of the rest mesh's first vertices");
  for (const std::int32_t v : line_vertices)
    if (v < 0 || static_cast<std::size_t>(v) >= surface_count_)
      throw std::invalid_argument("gpu shaft offsets: a constraint-line vertex off the surface");
  if (roll_vertices.size() < 3) throw std::invalid_argument("gpu shaft offsets: fewer than 3 vertices to set the roll");
  for (const std::int32_t v : roll_vertices)
    if (v < 0 || static_cast<std::size_t>(v) >= vertex_count_)
      throw std::invalid_argument("gpu shaft offsets: a roll vertex off the mesh");
  rest_.upload(std::span<const double>(detail::to_dvec4s(rest.vertices)));
  std::vector<std::int32_t> tets;
  std::vector<double> inverse;
  std::vector<std::vector<std::uint32_t>> of_vertex(surface_count_);
  for (std::size_t t = 0; t < tet_count_; ++t) {
    const Tet& tet = rest.tets[t];
    Eigen::Matrix3d dm;
    for (int k = 0; k < 3; ++k) dm.col(k) = rest.vertices[tet[k + 1]] - rest.vertices[tet[0]];
    const Eigen::Matrix3d dm_inverse = dm.inverse();  // as vertex_rotations takes it
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) inverse.push_back(dm_inverse(r, c));
      inverse.push_back(c == 0 ? std::abs(dm.determinant()) / 6.0 : 0.0);
    }
    for (const std::int32_t v : tet) {
      tets.push_back(v);
      if (static_cast<std::size_t>(v) < surface_count_) of_vertex[static_cast<std::size_t>(v)].push_back(static_cast<std::uint32_t>(t));
    }
  }
  std::vector<std::uint32_t> vertex_tets{0};
  for (const auto& list : of_vertex) vertex_tets.push_back(vertex_tets.back() + static_cast<std::uint32_t>(list.size()));
  for (const auto& list : of_vertex) vertex_tets.insert(vertex_tets.end(), list.begin(), list.end());
  if (!tets.empty()) {
    tets_.upload(std::span<const std::int32_t>(tets));
    tet_inverse_.upload(std::span<const double>(inverse));
  }
  vertex_tets_.upload(std::span<const std::uint32_t>(vertex_tets));
  std::vector<double> framed = detail::to_dvec4s(frame.rest_offset);
  for (std::size_t v = 0; v < surface_count_; ++v) framed[4 * v + 3] = frame.s[v];
  frame_.upload(std::span<const double>(framed));
  std::vector<double> parameters(SHAFT_PARAMETER_DOUBLES, 0.0);
  for (int k = 0; k < 3; ++k) parameters[SHAFT_PARAMETER_AXIS + static_cast<std::size_t>(k)] = axis_direction[k];
  parameters_.upload(std::span<const double>(parameters));
  std::vector<std::uint32_t> line(line_vertices.begin(), line_vertices.end());
  if (!line.empty()) line_.upload(std::span<const std::uint32_t>(line));
  const std::vector<std::uint32_t> roll(roll_vertices.begin(), roll_vertices.end());
  roll_.upload(std::span<const std::uint32_t>(roll));
}

void GpuShaftOffsets::record(gpu::Batch& batch, gpu::Buffer& positions, gpu::Buffer& offsets) {
  if (positions.size_bytes() < vertex_count_ * 4 * sizeof(double) || offsets.size_bytes() < surface_count_ * 4 * sizeof(double))
    throw std::logic_error("gpu shaft offsets: buffers smaller than the mesh");
  const std::uint32_t zero = 0;
  batch.upload(status_, std::as_bytes(std::span(&zero, 1)));
  ShaftOffsetsPush push{static_cast<std::uint32_t>(vertex_count_), static_cast<std::uint32_t>(surface_count_),
                        static_cast<std::uint32_t>(line_vertices_.size()), SHAFT_MODE_RIGID,
                        static_cast<std::uint32_t>(roll_count_), 0, 0, 0};
  const auto dispatch = [&](std::uint32_t mode, std::uint32_t items, const char* label) {
    push.mode = mode;
    batch.dispatch_1d(kernel_,
                      {positions, rest_, tets_, tet_inverse_, vertex_tets_, frame_, parameters_, offsets, line_,
                       line_offsets_, status_, roll_},
                      push, items, label);
  };
  dispatch(SHAFT_MODE_RIGID, SHAFT_WORKGROUP, "shaft_offsets_rigid");
  dispatch(SHAFT_MODE_OFFSETS, push.surface_count, "shaft_offsets");
  if (!line_vertices_.empty()) {
    dispatch(SHAFT_MODE_LINE, push.line_count, "shaft_offsets_line");
    batch.download(line_offsets_, line_read_);
  }
  batch.download(status_, status_read_);
}

std::optional<std::vector<Vec3>> GpuShaftOffsets::line_offsets() const {
  if (status_read_[0] != 0) return std::nullopt;
  const std::vector<Vec3> read = detail::from_dvec4s(line_read_);
  std::vector<Vec3> out(surface_count_, Vec3::Zero());
  for (std::size_t i = 0; i < line_vertices_.size(); ++i) out[static_cast<std::size_t>(line_vertices_[i])] = read[i];
  return out;
}

std::optional<std::vector<Vec3>> GpuShaftOffsets::run(const std::vector<Vec3>& positions) {
  if (positions.size() != vertex_count_) throw std::invalid_argument("gpu shaft offsets: positions of another mesh");
  gpu::Buffer shape(context_, vertex_count_ * 4 * sizeof(double));
  gpu::Buffer offsets(context_, surface_count_ * 4 * sizeof(double));
  std::vector<double> read(4 * surface_count_);
  gpu::Batch batch(context_);
  batch.upload<double>(shape, detail::to_dvec4s(positions));
  record(batch, shape, offsets);
  batch.download(offsets, read);
  batch.submit();
  if (status_read_[0] != 0) return std::nullopt;
  return detail::from_dvec4s(read);
}

}  // namespace sb
