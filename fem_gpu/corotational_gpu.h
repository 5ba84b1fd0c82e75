// The bend step on the GPU: the CPU reference's co-rotational FEM (same energy, same fixed
// point) solved iteratively in float32 compute shaders. See fem_gpu/README.md ("GPU solver").
//
// A solve is a sequence of rounds. Each round refreshes the per-tet rotations from the current
// positions (Mueller et al. 2016 iteration, warm-started from the last rotations), rebuilds the
// block-Jacobi preconditioner (inverse 3x3 vertex blocks), computes the true residual
// b - K(R) x, and runs up to `rotation_refresh_every` linear iterations (block-Jacobi PCG, or
// Chebyshev-accelerated block Jacobi) from x in ONE persistent workgroup. Several rounds go in
// one submit; between submits the host reads the per-round residuals and stops once a round
// starts (right after its refresh) below the tolerance: then x is the co-rotational fixed
// point to that tolerance, whatever the inner solves left over.
#pragma once

#include "fem_gpu/bend_solver.h"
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
  pcg,        // block-Jacobi preconditioned conjugate gradient (the default: fewer iterations)
  chebyshev,  // Chebyshev-accelerated block Jacobi; no dot products, spectrum estimated once
};

struct GpuSolveOptions {
  GpuMethod method = GpuMethod::pcg;
  // Iterations between rotation refreshes inside a round (1: every iteration, the exact
  // gradient; 0: only at the start of each round).
  int rotation_refresh_every = 1;
  int max_iterations = 5000;  // linear iterations in all
  // On |b - K(R(x)) x| / |W t + f| (b includes the rotated rest forces R K X), measured right
  // after a rotation refresh. 2e-6 lands within 0.1 mm of the CPU reference on DESIGN's beam.
  double tolerance = 2e-6;
  int rounds_per_submit = 4;       // the host checks convergence once per submit
  int rotation_iterations = 10;    // most Mueller steps per refresh (warm: usually 1 to 3)
  std::uint32_t workgroup_size = 256;  // the persistent workgroup; a power of two
  // Chebyshev: eigenvalue bounds of D^-1 K from the Lanczos tridiagonal of one PCG round of
  // this many iterations (the first Chebyshev solve runs it; the bounds are kept after).
  int spectrum_iterations = 100;
  double lambda_max_margin = 1.1;    // lambda_max = this * the largest Ritz value
  double lambda_min_fraction = 0.5;  // lambda_min = this * the smallest Ritz value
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
  void upload_loads(std::span<const PositionConstraint> constraints, std::span<const NodalForce> forces);
  void record_round(gpu::Batch& batch, const Round& round);
  // One PCG round that also records its Lanczos coefficients; sets spectrum_. Returns the
  // iterations done and adds the GPU time to gpu_ms.
  int estimate_spectrum(bool reset_rotations, double& gpu_ms);

  gpu::Context& context_;
  TetMesh mesh_;
  GpuSolveOptions options_;
  float mu_ = 0.0f;
  float lambda_ = 0.0f;
  double load_norm_ = 1.0;  // |W t + f| of the current solve
  int max_round_iterations_ = 1;  // lavapipe's loop limit (see round_iteration_limit)
  std::optional<Spectrum> spectrum_;
  gpu::ComputePipeline rotations_;
  gpu::ComputePipeline preconditioner_;
  std::optional<gpu::ComputePipeline> iterate_;  // rebuilt when the workgroup size changes
  // In FEM_BINDING_* order (compute_shaders/fem.h).
  std::vector<gpu::Buffer> buffers_;
};

}  // namespace sb::fem
