// The bend step on the GPU: the CPU reference's co-rotational FEM (same energy, same fixed
// point) solved iteratively in float32 compute shaders. See fem_gpu/README.md ("GPU solver").
//
// Nonlinear PCG on the corotated energy, preconditioned by block Jacobi plus a coarse level of
// aggregate rigid modes (its matrix factored on the host at the solve's warm start). Every step
// of an iteration is a dispatch over many workgroups (the tet forces, the per-vertex gathers and
// updates, the coarse level, and a one-workgroup reduction that also does the iteration's scalar
// work and the stop tests on the device), so a solve is one submission of up to
// `iterations_per_submit` iterations (the steps after convergence return at once) and the host
// reads back only the state and the result.
#pragma once

#include "fem_gpu/bend_solver.h"
#include "fem_gpu/coarse_level.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>

namespace sb::gpu {
class Batch;
struct BatchTimings;
class Context;
}  // namespace sb::gpu

namespace sb::fem {

struct GpuSolveOptions {
  int max_iterations = 10000;  // PCG iterations in all
  // On |b - K(R(x)) x| / |W (t - X) + f| (b includes the rotated rest forces R K X), right after
  // the rotation refresh each iteration makes. The residual is dominated by stiff local modes and
  // says little about the soft ones, so this is set from the distance to the CPU reference it
  // leaves on the pipeline's own frames (`compare`'s fem_positions row: with the line at 1e5 N/m,
  // 2e-4 left up to 0.45 mm, 5e-5 up to 0.021 mm, 2e-5 0.015 mm; fem_gpu/README.md, "GPU
  // solver"). The denominator grows with the line's weight: at 1e6 N/m 5e-5 left 0.23 mm, 5e-6
  // 0.033 mm on compare's test shot.
  double tolerance = 5e-6;
  // Most iterations recorded in one submission; the host submits again only while the device has
  // not stopped. The first submission plans for the larger of the last two solves' counts and a
  // quarter more (64 for a solver's first solve), each further one twice the one before: the
  // steps after the stop return at once, but each still costs a dispatch.
  int iterations_per_submit = 256;
  // The block-Jacobi blocks are rebuilt from the rotations of the moment every this many
  // iterations (the rotations are refreshed every iteration).
  int preconditioner_every = 32;
  int rotation_iterations = 10;    // most Mueller steps per refresh (warm: usually 1 to 3)
  // Mueller steps from the warm start's rigid rotation at the start of each solve; the iteration gains about 3x a
  // step, so this converges rotations of any size a bend step sees.
  int start_rotation_iterations = 40;
  std::uint32_t workgroup_size = 64;  // every kernel's; a power of two
  // The coarse level: the rigid motions of this many vertex aggregates (recursive bisection of
  // the rest shape; at most one per 16 vertices), added to block Jacobi as M^-1 = D^-1 +
  // Z (Z^T K Z)^-1 Z^T with K at the warm start's rotations, so the soft modes block Jacobi
  // barely reaches (the blade swinging about the hosel) converge. 0: block Jacobi alone.
  int coarse_aggregates = 64;
  // The coarse level is factored again (16 to 27 ms of host time) only when two aggregates have
  // turned against each other by more than this (degrees) since its last factorization, or the
  // constraints' weights changed; until then C^-1 is used in each aggregate's frame of that
  // factorization (turned by the aggregate's rotation since, the Kabsch fit of its members), which
  // is exact for a rigid motion of the whole mesh. 0: factored every solve.
  double coarse_refactor_deg = 5.0;
  // With the coarse level: the most a vertex may move in one iteration (m; 0: no limit). The
  // Newton step along a direction with K(R) fixed ignores that a linearised rotation stretches,
  // and the coarse level's directions rotate whole aggregates: unlimited, a solve from rest diverges.
  double max_step_m = 0.01;
  // Also converged once this many consecutive iterations each moved no vertex more than
  // step_tolerance_m (0: off). The residual test alone never fires on small bends: the float
  // residual's floor is absolute, so relative to a small load it stays above the tolerance
  // while the shape no longer moves (fem_gpu/README.md, "Stopping").
  double step_tolerance_m = 3e-7;
  int stall_iterations = 4;
};

// A stage recorded after the solve's iterations in each of its submissions, reading the shape
// the device reached there (the last submission's is the solve's result): the solve and what
// follows it make one submission, not two.
class SolveFollower {
 public:
  virtual ~SolveFollower() = default;
  // Where the solve writes its shape for the follower: dvec4 per vertex (w 0), x_ref + u.
  virtual gpu::Buffer& solved_positions() = 0;
  virtual void record_after_solve(gpu::Batch& batch) = 0;
  // Once each submission ran: its dispatches' timings (the follower's by its own labels).
  virtual void ran(const gpu::BatchTimings& timings) = 0;
};

class GpuCorotationalSolver final : public BendSolver {
 public:
  // Uploads the mesh's rest data once. Throws FemError if validate(mesh) reports problems, or
  // std::invalid_argument for a workgroup size that is not a power of two or too large.
  GpuCorotationalSolver(gpu::Context& context, TetMesh rest_mesh, Material material, GpuSolveOptions options = {});
  ~GpuCorotationalSolver() override;

  // As CorotationalSolver::solve (same checks and errors), but `last_update_m` is not computed
  // (NaN). `outer_iterations` counts submissions,
  // `linear_iterations` the PCG iterations.
  SolveResult solve(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start = {},
                    std::span<const NodalForce> forces = {}) override;
  // solve(), with `follower` recorded after the iterations of each submission. gpu_milliseconds
  // holds the solve's dispatches only.
  SolveResult solve_followed(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start,
                             SolveFollower* follower);
  std::string name() const override;

  const GpuSolveOptions& options() const { return options_; }
  void set_options(const GpuSolveOptions& options);
  // How often the coarse level was factored (once a solve at most).
  int coarse_factorizations() const { return coarse_factorizations_; }

 private:
  // W and W t + f per vertex (double) and the residual scale.
  void set_loads(std::span<const PositionConstraint> constraints, std::span<const NodalForce> forces);
  // Into the solve's first submission: x_ref = float(positions), u = what float cut off, the
  // constraint right-hand side W (t - x_ref) + f (in double) and the zeroed state; and
  // start_rotation_, the rigid rotation of `positions` against the rest shape.
  void upload_start(gpu::Batch& batch, std::span<const Vec3> positions);
  // Into every submission, with the coarse level: its basis at `positions` (the warm start, then
  // the shape the last submission reached), the aggregates' rotations since its factorization
  // and, when it is factored again, C^-1 at `positions`.
  void upload_coarse(gpu::Batch& batch, std::span<const Vec3> positions);
  // x_ref + u, in double.
  std::vector<Vec3> positions_of(std::span<const std::array<float, 4>> correction) const;
  SolveResult run_solve(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start,
                        std::span<const NodalForce> forces, SolveFollower* follower);
  // The shape into the follower's buffer, then the follower's own work.
  void record_follower(gpu::Batch& batch, SolveFollower& follower);
  // `iterations` PCG iterations (after the warm start's residual when `start`).
  void record_iterations(gpu::Batch& batch, bool start, int first_iteration, int iterations);

  gpu::Context& context_;
  TetMesh mesh_;
  GpuSolveOptions options_;
  float mu_ = 0.0f;
  float lambda_ = 0.0f;
  double load_norm_ = 1.0;  // |W (t - X) + f| of the current solve
  std::vector<Eigen::Matrix3d> constraint_matrix_;  // W per vertex, current solve
  std::vector<Vec3> load_;                          // W t + f per vertex
  std::vector<Vec3> reference_;                     // x_ref as uploaded (float values)
  // The last two solves' iterations, to plan the next: the pipeline's passes alternate, the
  // first needing more than the second.
  std::array<int, 2> recent_iterations_{};
  Eigen::Quaterniond start_rotation_ = Eigen::Quaterniond::Identity();  // the warm start's rigid rotation
  CoarseLevel coarse_;  // empty: block Jacobi alone
  std::vector<Vec3> coarse_positions_;              // the shape of its last factorization
  std::vector<Eigen::Matrix3d> coarse_constraints_;  // W then
  int coarse_factorizations_ = 0;
  // Rebuilt when the workgroup size changes: fem_rotations, fem_preconditioner, fem_tet_forces,
  // fem_vertex, fem_coarse, fem_reduce.
  struct Kernels;
  std::unique_ptr<Kernels> kernels_;
  // fem_positions, made at the first followed solve (it needs shaderFloat64).
  std::unique_ptr<gpu::ComputePipeline> positions_kernel_;
  // In FEM_BINDING_* order (compute_shaders/fem.h).
  std::vector<gpu::Buffer> buffers_;
};

}  // namespace sb::fem
