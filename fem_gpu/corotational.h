// Quasi-static co-rotational linear FEM on linear tets, CPU reference (Eigen).
//
// Energy (what solve() minimises):
//   sum over tets   1/2 (R^T x - X)^T K_e (R^T x - X)      warped linear elasticity
// + sum over constraints 1/2 (x_v - t)^T W (x_v - t)          soft position penalties
// - sum over forces f . (x_v - X_v)                           external nodal loads
// where X is the rest shape, K_e the linear element stiffness and R the rotation of the tet's
// deformation gradient F = Ds Dm^-1 (polar part, determinant fixed so R is a rotation).
// With R held fixed the energy is quadratic; solve() alternates "R from x" and the linear solve
//   (sum R K_e R^T + W) x = sum R K_e X + W t + f
// until no vertex moves by more than SolveOptions::tolerance_m, Anderson-mixing the shapes the
// rotations come from in the slow tail of that fixed-point iteration. See fem_gpu/README.md.
//
// Errors: bad input (degenerate or inverted tets, unused vertices, constraints that leave a rigid
// mode free, out-of-range indices, non-finite values) throws FemError before anything is solved.
// validate() returns the same findings as a list for callers that want to check without throwing.
// Running out of outer iterations is not an error: SolveResult::converged says so.
#pragma once

#include "geometry/types.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb::fem {

// Isotropic linear elasticity. The default E makes a solid 30 x 20 mm rectangle as stiff in
// bending as a flex-85 shaft (EI = 310 N m^2) when it bends across its 20 mm thickness, i.e. the
// deflection is along the 20 mm side: I = 0.030 * 0.020^3 / 12 = 2.0e-8 m^4, E = 310 / I.
struct Material {
  double youngs_modulus = 15.5e9;  // Pa
  double poisson_ratio = 0.3;
};

// Pulls one vertex toward `target` with stiffness `weight` (N/m). With axis == 0 the pull acts
// in all directions; with a unit `axis` only the component along it is pulled (W = weight a a^T),
// which prescribes one displacement component and leaves the others free.
struct PositionConstraint {
  std::int32_t vertex = 0;
  Vec3 target = Vec3::Zero();
  double weight = 0.0;
  Vec3 axis = Vec3::Zero();
};

struct NodalForce {
  std::int32_t vertex = 0;
  Vec3 force = Vec3::Zero();  // N
};

struct SolveOptions {
  double tolerance_m = 1e-6;  // stop when no vertex moved more than this in one outer iteration
  int max_outer_iterations = 50;
  // Anderson acceleration of the outer loop over this many past iterates; 0: the plain
  // lagged-rotation iteration (each outer iteration solves with the rotations of the last).
  int anderson_depth = 3;
};

struct SolveResult {
  std::vector<Vec3> positions;
  int outer_iterations = 0;   // linear solves done
  double last_update_m = 0.0; // max vertex move in the last outer iteration
  double milliseconds = 0.0;
  bool converged = false;
  std::string message;        // why it stopped
  // Iterative solvers (GpuCorotationalSolver) only: linear iterations in all, the relative
  // residual |b - K(R(x)) x| / |W (t - X) + f| at `positions`, and GPU time from timestamps.
  int linear_iterations = 0;
  double relative_residual = 0.0;
  std::optional<double> gpu_milliseconds;
};

class FemError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Checks the mesh: indices, degenerate (flat) and inverted tets, vertices in no tet. Returns one
// line per kind of problem; empty means fine.
std::vector<std::string> validate(const TetMesh& mesh);

// Also checks the constraints and forces (indices, finite values, positive weights) and, per
// connected part of the mesh, that the constraints pin all six rigid motions (e.g. three
// non-collinear fully constrained vertices); otherwise the system is singular.
std::vector<std::string> validate(const TetMesh& mesh, std::span<const PositionConstraint> constraints,
                                  std::span<const NodalForce> forces = {});

// validate()'s findings as one line, "; "-separated (FemError messages).
std::string join_problems(const std::vector<std::string>& problems);

// Lame parameters of an isotropic material; throws FemError unless E > 0 and -1 < nu < 0.5.
struct LameParameters {
  double lambda = 0.0;
  double mu = 0.0;
};
LameParameters lame_parameters(const Material& material);

class CorotationalSolver {
 public:
  // Precomputes the per-tet rest data and analyses the sparsity pattern once.
  // Throws FemError if validate(mesh) reports problems.
  CorotationalSolver(TetMesh rest_mesh, Material material);

  // Solves for the deformed positions. `warm_start` is empty (start from rest) or one position
  // per vertex, e.g. the previous frame's result. Throws FemError on invalid constraints or
  // forces, or when the factorization finds the system singular.
  SolveResult solve(std::span<const PositionConstraint> constraints,
                    std::span<const Vec3> warm_start = {}, const SolveOptions& options = {},
                    std::span<const NodalForce> forces = {});

  // The total energy above at `positions` (J), with its elastic part, the rotations taken from
  // `positions`. Not part of solve(): nothing downstream of the bend step reads it, and it costs a
  // rotation pass and a loop over the tets (about 1.2 ms on the stick).
  struct Energy {
    double total = 0.0;
    double elastic = 0.0;
  };
  Energy energy(std::span<const Vec3> positions, std::span<const PositionConstraint> constraints,
                std::span<const NodalForce> forces = {});

  const TetMesh& rest_mesh() const { return mesh_; }
  const Material& material() const { return material_; }

 private:
  // Per-tet rest data: the shape-function gradients g_a (rows of Dm^-1, g_0 = -g_1-g_2-g_3) and
  // the volume. K_e follows from them: K_ab = V (mu (g_a.g_b) I + mu g_b g_a^T + lambda g_a g_b^T).
  struct RestTet {
    std::array<Vec3, 4> gradients;
    double volume = 0.0;
  };

  void compute_rotations(std::span<const Vec3> positions);
  void assemble(std::span<const PositionConstraint> constraints, std::span<const NodalForce> forces);
  double elastic_energy(std::span<const Vec3> positions) const;
  Eigen::Matrix3d deformation_gradient(std::size_t tet, std::span<const Vec3> positions) const;

  TetMesh mesh_;
  Material material_;
  double lambda_ = 0.0;
  double mu_ = 0.0;
  std::vector<RestTet> rest_;
  std::vector<int> part_of_vertex_;  // connected part of the mesh, for the rigid-mode check
  int part_count_ = 0;
  std::vector<Eigen::Matrix3d> rotations_;

  // The 3n x 3n system, pattern fixed at construction, as the factorization reads it: its lower
  // triangle moved by a fill-reducing order (AMD) into an upper one, assembled in place, so that
  // no copy is made at each factorization. For each tet the 78 slots in matrix_.valuePtr() of
  // its lower-triangle entries (4 diagonal blocks x 6, then 6 vertex pairs x 9), and for each
  // vertex the 6 slots of its diagonal block (for constraints).
  Eigen::SparseMatrix<double> matrix_;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order_, order_inverse_;
  std::vector<std::array<int, 78>> tet_slots_;
  std::vector<std::array<int, 6>> vertex_slots_;
  // Each tet's share of the system, made in parallel before it is summed in tet order.
  struct TetTerms {
    std::array<double, 78> entries;  // in tet_slots_'s order
    std::array<Vec3, 4> forces;
  };
  std::vector<TetTerms> tet_terms_;
  Eigen::VectorXd rhs_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>> ldlt_;
};

}  // namespace sb::fem
