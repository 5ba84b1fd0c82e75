// PCG's coarse level in the GPU solver (fem_gpu/README.md, "Coarse level"): the rigid motions of
// vertex aggregates, added to block Jacobi as M^-1 = D^-1 + Z C^-1 Z^T, C = Z^T (K(R) + W) Z.
// The host side, in double: the aggregates, built once from the rest shape; per solve the basis Z
// and each aggregate's rotation since the last factorization, and C^-1 when it is factored again,
// in the layouts compute_shaders/fem.h gives them. The correction itself is applied on the GPU,
// by fem_coarse and fem_vertex (compute_shaders/). No GPU here.
#pragma once

#include "fem_gpu/corotational.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace sb::fem {

class CoarseLevel {
 public:
  CoarseLevel() = default;  // none: block Jacobi alone
  // `count` aggregates of the rest shape by recursive bisection across the longest side of the
  // bounding box (ties by index, so the result is deterministic); 0: none.
  CoarseLevel(const TetMesh& rest, std::size_t count);

  bool empty() const { return offsets_.empty(); }
  std::size_t aggregate_count() const { return empty() ? 0 : offsets_.size() - 1; }
  // Each aggregate's members are members[offsets[a]] .. members[offsets[a + 1] - 1].
  std::span<const std::uint32_t> offsets() const { return offsets_; }
  // The offsets, the members and each vertex's aggregate, one after the other (FEM_BINDING_COARSE_MAP).
  std::vector<std::uint32_t> gpu_map() const;

  // Per vertex: its offset d from its aggregate's centre in `positions` (Z's rows at v are
  // [I, -[d]x]), as FEM_BINDING_COARSE_BASIS holds it.
  std::vector<std::array<float, 4>> basis(std::span<const Vec3> positions) const;
  // C^-1 with Z and K at `positions` (K at their rotations) and `constraint_matrix` (W per
  // vertex), in 4x4 blocks: block row 2a + j holds dofs 6a + 3j .. 6a + 3j + 2, then 0. Throws
  // FemError when C is not positive definite.
  std::vector<std::array<float, 4>> factor(const TetMesh& rest, std::span<const Vec3> positions,
                                           std::span<const Eigen::Matrix3d> constraint_matrix,
                                           const LameParameters& lame) const;
  // Per aggregate, the rotation that best takes its members from `from` to `to` about their
  // centres (Kabsch: the polar factor of their cross-covariance).
  std::vector<Eigen::Matrix3d> rotations(std::span<const Vec3> from, std::span<const Vec3> to) const;

 private:
  std::vector<Vec3> centres(std::span<const Vec3> positions) const;

  std::vector<std::uint32_t> offsets_, members_, aggregate_of_;
};

}  // namespace sb::fem
