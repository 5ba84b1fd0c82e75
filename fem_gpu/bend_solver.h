// The bend step behind one signature: the CPU reference (CorotationalSolver, direct sparse
// solves) and the GPU solver (GpuCorotationalSolver, iterative, Vulkan compute) solve the same
// problem, so a test or benchmark can run both on the same input and compare.
#pragma once

#include "fem_gpu/corotational.h"

#include <span>
#include <string>

namespace sb::fem {

class BendSolver {
 public:
  virtual ~BendSolver() = default;
  // `warm_start`: empty (start from rest) or one position per vertex, e.g. the previous frame.
  virtual SolveResult solve(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start = {},
                            std::span<const NodalForce> forces = {}) = 0;
  virtual std::string name() const = 0;
};

// CorotationalSolver with its options fixed at construction.
class CpuBendSolver final : public BendSolver {
 public:
  CpuBendSolver(TetMesh rest_mesh, Material material, SolveOptions options = {})
      : solver_(std::move(rest_mesh), material), options_(options) {}
  SolveResult solve(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start = {},
                    std::span<const NodalForce> forces = {}) override {
    return solver_.solve(constraints, warm_start, options_, forces);
  }
  std::string name() const override { return "cpu-ldlt"; }

 private:
  CorotationalSolver solver_;
  SolveOptions options_;
};

}  // namespace sb::fem
