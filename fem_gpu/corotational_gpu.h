// The bend step on the GPU: the CPU reference's co-rotational FEM (same energy, same fixed
// point) solved iteratively in float32 compute shaders. See fem_gpu/README.md ("GPU solver").
//
// A solve is a sequence of rounds. Each round refreshes the per-tet rotations from the current
// positions (Mueller et al. 2016 iteration, warm-started from the last rotations; from the
// identity at the start of a solve), rebuilds the block-Jacobi preconditioner (inverse 3x3
// vertex blocks), computes the true residual b - K(R) x, and runs as many linear iterations
// (PCG, preconditioned by block Jacobi plus a coarse level of aggregate rigid modes whose
// matrix the host factors per submit; or Chebyshev-accelerated block Jacobi) as lavapipe's loop
// limit allows, refreshing the rotations every `rotation_refresh_every`, in ONE persistent
// workgroup. Several rounds go in one submit; between submits the host reads the per-round
// residuals, stops once one right after a refresh is below the tolerance, and moves the
// correction u into the reference positions (x = x_ref + u, compute_shaders/fem.h) so that
// float keeps resolving x.
#pragma once

#include "fem_gpu/bend_solver.h"
#include "fem_gpu/coarse_level.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

#include <cstdint>
#include <optional>

namespace sb::gpu {
class Batch;
class Context;
}  // namespace sb::gpu

namespace sb::fem {

enum class GpuMethod {
  // Nonlinear conjugate gradient, preconditioned by block Jacobi plus the coarse level
  // (GpuSolveOptions::coarse_aggregates). The default: tens of iterations to 0.1 mm of the CPU
  // where Chebyshev needs thousands, and it does not diverge from the rest shape.
  pcg,
  // Chebyshev-accelerated block Jacobi: no dot products, half the work per iteration, spectrum
  // estimated once; needs about twice PCG's iterations and diverges from the rest shape.
  chebyshev,
};

struct GpuSolveOptions {
  GpuMethod method = GpuMethod::pcg;
  // Iterations between rotation refreshes inside a round (1: every iteration, the exact
  // gradient; 0: only at the start of each round).
  int rotation_refresh_every = 1;
  int max_iterations = 10000;  // linear iterations in all
  // On |b - K(R(x)) x| / |W (t - X) + f| (b includes the rotated rest forces R K X), measured
  // right after a rotation refresh. The residual is dominated by stiff local modes and says
  // little about the soft ones, so this is set from the distance to the CPU reference it
  // leaves (fem_gpu/README.md, "GPU solver").
  double tolerance = 2e-4;
  int rounds_per_submit = 4;       // the host checks convergence once per submit
  int rotation_iterations = 10;    // most Mueller steps per refresh (warm: usually 1 to 3)
  // Mueller steps from the identity at the start of each solve; the iteration gains about 3x a
  // step, so this converges rotations of any size a bend step sees.
  int start_rotation_iterations = 40;
  std::uint32_t workgroup_size = 256;  // the persistent workgroup; a power of two
  // Chebyshev: eigenvalue bounds of D^-1 K from the Lanczos tridiagonal of one PCG round of
  // this many iterations (the first Chebyshev solve runs it; the bounds are kept after).
  int spectrum_iterations = 100;
  double lambda_max_margin = 1.1;    // lambda_max = this * the largest Ritz value
  // lambda_min = this * the smallest Ritz value, which after a short Lanczos run lies far
  // above the true smallest eigenvalue, so the bound must be generous (fem_gpu/README.md,
  // "GPU solver", has the fractions measured).
  double lambda_min_fraction = 0.1;
  // PCG's coarse level: the rigid motions of this many vertex aggregates (recursive bisection of
  // the rest shape; at most one per 16 vertices), added to block Jacobi as M^-1 = D^-1 +
  // Z (Z^T K Z)^-1 Z^T with K at the warm start's rotations, so the soft modes block Jacobi
  // barely reaches (the blade swinging about the hosel) converge. 0: block Jacobi alone.
  // Chebyshev does not use it.
  int coarse_aggregates = 64;
  // PCG with the coarse level: the most a vertex may move in one iteration (m; 0: no limit). The Newton step along a
  // direction with K(R) fixed ignores that a linearised rotation stretches, and the coarse
  // level's directions rotate whole aggregates: unlimited, a solve from rest diverges.
  double max_step_m = 0.01;
  // PCG: also converged once this many consecutive iterations each moved no vertex more than
  // step_tolerance_m (0: off). The residual test alone never fires on small bends: the float
  // residual's floor is absolute, so relative to a small load it stays above the tolerance
  // while the shape no longer moves (fem_gpu/README.md, "Stopping").
  double step_tolerance_m = 3e-7;
  int stall_iterations = 4;
};

class GpuCorotationalSolver final : public BendSolver {
 public:
  // Uploads the mesh's rest data once. Throws FemError if validate(mesh) reports problems, or
  // std::invalid_argument for a workgroup size that is not a power of two or too large.
  GpuCorotationalSolver(gpu::Context& context, TetMesh rest_mesh, Material material, GpuSolveOptions options = {});
  ~GpuCorotationalSolver() override;

  // As CorotationalSolver::solve (same checks and errors), but `energy`, `elastic_energy` and
  // `last_update_m` are not computed (NaN). `outer_iterations` counts rounds (rotation refreshes),
  // `linear_iterations` the PCG or Chebyshev iterations.
  SolveResult solve(std::span<const PositionConstraint> constraints, std::span<const Vec3> warm_start = {},
                    std::span<const NodalForce> forces = {}) override;
  std::string name() const override;

  const GpuSolveOptions& options() const { return options_; }
  void set_options(const GpuSolveOptions& options);

  // Eigenvalue bounds of D^-1 K the Chebyshev rounds use (empty until estimated).
  struct Spectrum {
    double lambda_min = 0.0;
    double lambda_max = 0.0;
  };
  const std::optional<Spectrum>& spectrum() const { return spectrum_; }
  // Longest round the persistent kernel can run (lavapipe's loop limit, see the .cpp).
  int max_round_iterations() const { return max_round_iterations_; }

 private:
  struct Round;
  // W and W t + f per vertex (double, kept for set_reference) and the residual scale.
  void set_loads(std::span<const PositionConstraint> constraints, std::span<const NodalForce> forces);
  // x_ref = float(positions), u = the rest (see compute_shaders/fem.h), and the constraint
  // right-hand side W (t - x_ref) + f, computed in double.
  void set_reference(std::span<const Vec3> positions);
  std::vector<Vec3> positions() const;  // x_ref + u, in double
  // The coarse level's basis and C^-1 at `positions` (their rotations and aggregate centres) and
  // the current constraints, uploaded for the solve.
  void set_coarse(std::span<const Vec3> positions);
  void record_round(gpu::Batch& batch, const Round& round);
  // One PCG round that also records its Lanczos coefficients; sets spectrum_. Returns the
  // iterations done and adds the GPU time to gpu_ms.
  int estimate_spectrum(bool reset_rotations, double& gpu_ms, double& residual_sq);

  gpu::Context& context_;
  TetMesh mesh_;
  GpuSolveOptions options_;
  float mu_ = 0.0f;
  float lambda_ = 0.0f;
  double load_norm_ = 1.0;  // |W (t - X) + f| of the current solve
  std::vector<Eigen::Matrix3d> constraint_matrix_;  // W per vertex, current solve
  std::vector<Vec3> load_;                          // W t + f per vertex
  std::vector<Vec3> reference_;                     // x_ref as uploaded (float values)
  int max_round_iterations_ = 1;  // lavapipe's loop limit (see round_iteration_limit)
  std::optional<Spectrum> spectrum_;
  CoarseLevel coarse_;  // empty: block Jacobi alone (or Chebyshev)
  gpu::ComputePipeline rotations_;
  gpu::ComputePipeline preconditioner_;
  std::optional<gpu::ComputePipeline> iterate_;  // rebuilt when the workgroup size changes
  // In FEM_BINDING_* order (compute_shaders/fem.h).
  std::vector<gpu::Buffer> buffers_;
};

}  // namespace sb::fem
