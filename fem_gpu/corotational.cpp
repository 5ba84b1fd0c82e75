#include "fem_gpu/corotational.h"

#include "geometry/parallel.h"
#include "geometry/rigid_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

namespace sb::fem {
namespace {

// A rigid motion whose constraint stiffness is below this fraction of the stiffest one is free.
constexpr double kFreeRigidModeRatio = 1e-9;
// A pivot below this fraction of the largest is roundoff: the system is singular.
constexpr double kSingularPivotRatio = 1e-14;
constexpr std::size_t kListedIndices = 5;

bool finite(const Vec3& v) { return v.allFinite(); }

// "inverted tets: 2 (3, 17)", listing at most kListedIndices indices.
std::string describe(const std::vector<std::size_t>& indices, const std::string& what) {
  std::ostringstream out;
  out << what << ": " << indices.size() << " (";
  for (std::size_t i = 0; i < std::min(indices.size(), kListedIndices); ++i) {
    out << (i ? ", " : "") << indices[i];
  }
  out << (indices.size() > kListedIndices ? ", ...)" : ")");
  return out.str();
}

// W / weight: the directions a constraint pulls in.
Eigen::Matrix3d direction_projector(const PositionConstraint& c) {
  if (c.axis.isZero()) return Eigen::Matrix3d::Identity();
  const Vec3 a = c.axis.normalized();
  return a * a.transpose();
}

Eigen::Matrix3d cross_matrix(const Vec3& p) {
  Eigen::Matrix3d m;
  m << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return m;
}

// Connected parts of the mesh through shared tet vertices; vertices in no tet get -1.
// Assumes the tets' indices are in range.
std::vector<int> connected_parts(const TetMesh& mesh, int& part_count) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const Tet& t : mesh.tets) {
    for (int k = 0; k < 4; ++k) {
      used[t[k]] = true;
      parent[root(t[k])] = root(t[0]);
    }
  }
  std::vector<int> part(mesh.vertices.size(), -1);
  std::vector<int> id_of_root(mesh.vertices.size(), -1);
  part_count = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (!used[v]) continue;
    int& id = id_of_root[root(static_cast<int>(v))];
    if (id < 0) id = part_count++;
    part[v] = id;
  }
  return part;
}

std::vector<std::string> mesh_problems(const TetMesh& mesh) {
  std::vector<std::string> problems;
  if (mesh.tets.empty()) problems.push_back("the mesh has no tets");
  std::vector<std::size_t> bad_vertices;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (!finite(mesh.vertices[v])) bad_vertices.push_back(v);
  }
  if (!bad_vertices.empty()) problems.push_back(describe(bad_vertices, "non-finite vertices"));

  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  std::vector<std::size_t> out_of_range, repeated, flat, inverted;
  for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
    const Tet& t = mesh.tets[i];
    if (std::any_of(t.begin(), t.end(), [n](std::int32_t v) { return v < 0 || v >= n; })) {
      out_of_range.push_back(i);
      continue;
    }
    std::array<std::int32_t, 4> sorted = t;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      repeated.push_back(i);
      continue;
    }
    const double ratio = tet_shape_ratio(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]],
                                         mesh.vertices[t[3]]);
    if (ratio < -kFlatTetRatio) {
      inverted.push_back(i);
    } else if (!(ratio > kFlatTetRatio)) {  // also catches NaN
      flat.push_back(i);
    }
  }
  if (!out_of_range.empty()) problems.push_back(describe(out_of_range, "tets with a vertex index out of range"));
  if (!repeated.empty()) problems.push_back(describe(repeated, "tets that repeat a vertex"));
  if (!inverted.empty()) problems.push_back(describe(inverted, "inverted tets (negative volume)"));
  if (!flat.empty()) problems.push_back(describe(flat, "degenerate (flat) tets"));
  if (!out_of_range.empty()) return problems;  // the vertex-use check below needs valid indices

  std::vector<bool> used(mesh.vertices.size(), false);
  for (const Tet& t : mesh.tets) {
    for (std::int32_t v : t) used[v] = true;
  }
  std::vector<std::size_t> unused;
  for (std::size_t v = 0; v < used.size(); ++v) {
    if (!used[v]) unused.push_back(v);
  }
  if (!unused.empty()) problems.push_back(describe(unused, "vertices in no tet"));
  return problems;
}

// Constraint and force checks, including the rigid motions each connected part leaves free:
// a rigid motion u(p) = t + w x p costs sum (J u)^T P (J u) with J = [I, -[p]x]; a null vector of
// sum J^T P J is a motion no constraint resists. Weights are left out on purpose: a low blade
// weight is small, not missing.
std::vector<std::string> load_problems(const TetMesh& mesh, const std::vector<int>& part_of_vertex,
                                       int part_count,
                                       std::span<const PositionConstraint> constraints,
                                       std::span<const NodalForce> forces) {
  std::vector<std::string> problems;
  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  std::vector<std::size_t> bad_index, bad_weight, bad_target, bad_axis, bad_force;
  for (std::size_t i = 0; i < constraints.size(); ++i) {
    const PositionConstraint& c = constraints[i];
    if (c.vertex < 0 || c.vertex >= n) bad_index.push_back(i);
    if (!(c.weight > 0.0) || !std::isfinite(c.weight)) bad_weight.push_back(i);
    if (!finite(c.target)) bad_target.push_back(i);
    if (!finite(c.axis)) bad_axis.push_back(i);
  }
  for (std::size_t i = 0; i < forces.size(); ++i) {
    if (forces[i].vertex < 0 || forces[i].vertex >= n || !finite(forces[i].force)) bad_force.push_back(i);
  }
  if (!bad_index.empty()) problems.push_back(describe(bad_index, "constraints with a vertex index out of range"));
  if (!bad_weight.empty()) problems.push_back(describe(bad_weight, "constraints whose weight is not positive and finite"));
  if (!bad_target.empty()) problems.push_back(describe(bad_target, "constraints with a non-finite target"));
  if (!bad_axis.empty()) problems.push_back(describe(bad_axis, "constraints with a non-finite axis"));
  if (!bad_force.empty()) problems.push_back(describe(bad_force, "forces with a vertex index out of range or a non-finite value"));
  if (!problems.empty()) return problems;

  // Per part: centroid and size, so the 6x6 test is scale-free.
  std::vector<Vec3> lo(part_count, Vec3::Constant(INFINITY)), hi(part_count, Vec3::Constant(-INFINITY));
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (part_of_vertex[v] < 0) continue;
    lo[part_of_vertex[v]] = lo[part_of_vertex[v]].cwiseMin(mesh.vertices[v]);
    hi[part_of_vertex[v]] = hi[part_of_vertex[v]].cwiseMax(mesh.vertices[v]);
  }
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  std::vector<Matrix6d> rigid(part_count, Matrix6d::Zero());
  for (const PositionConstraint& c : constraints) {
    const int part = part_of_vertex[c.vertex];
    if (part < 0) continue;
    const double size = std::max((hi[part] - lo[part]).maxCoeff(), 1e-300);
    const Vec3 p = (mesh.vertices[c.vertex] - 0.5 * (lo[part] + hi[part])) / size;
    Eigen::Matrix<double, 3, 6> j;
    j << Eigen::Matrix3d::Identity(), -cross_matrix(p);
    rigid[part] += j.transpose() * direction_projector(c) * j;
  }
  for (int part = 0; part < part_count; ++part) {
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(rigid[part], Eigen::EigenvaluesOnly);
    const auto& values = eigen.eigenvalues();  // ascending
    const double largest = values(5);
    int free_modes = 0;
    for (int k = 0; k < 6; ++k) free_modes += values(k) <= kFreeRigidModeRatio * largest ? 1 : 0;
    if (free_modes > 0) {
      std::ostringstream out;
      out << "the constraints leave " << free_modes << " of 6 rigid motions of mesh part " << part
          << " free (the system is singular): constrain at least 3 non-collinear vertices of it";
      problems.push_back(out.str());
    }
  }
  return problems;
}

Eigen::Map<Eigen::VectorXd> flat(std::vector<Vec3>& positions) {
  return {positions.data()->data(), 3 * static_cast<Eigen::Index>(positions.size())};
}

// Anderson acceleration (type II, Walker and Ni 2011) of the fixed-point map x -> G(x) that the
// outer loop iterates: the next x mixes the last few G(x) so that their residuals G(x) - x
// cancel in the least-squares sense. The lagged-rotation iteration converges only linearly
// (about 0.4 per iteration in the tail on a bent shaft, from the soft roll and free-end modes);
// this removes most of that tail. Depth 0 is the plain iteration x_{k+1} = G(x_k).
class Anderson {
 public:
  explicit Anderson(int depth) : depth_(std::max(depth, 0)) {}

  Eigen::VectorXd next(const Eigen::VectorXd& x, const Eigen::VectorXd& g) {
    if (depth_ == 0) return g;
    const Eigen::VectorXd f = g - x;
    const bool has_previous = previous_f_.size() > 0;
    const double ratio = has_previous ? f.norm() / previous_f_.norm() : 0.0;
    if (ratio >= 1.0) {
      // Far from the solution (large rotations still settling) mixing can hurt: when the
      // residual did not shrink, forget the history.
      residual_steps_.clear();
      value_steps_.clear();
    } else if (has_previous) {
      residual_steps_.push_back(f - previous_f_);
      value_steps_.push_back(g - previous_g_);
      if (static_cast<int>(residual_steps_.size()) > depth_) {
        residual_steps_.erase(residual_steps_.begin());
        value_steps_.erase(value_steps_.begin());
      }
    }
    previous_f_ = f;
    previous_g_ = g;
    // Mix only in the slow linear tail; while the plain iteration converges fast, follow it:
    // mixing slows down large rigid rotations from rest (fem_gpu/README.md, "Solver").
    if (residual_steps_.empty() || ratio <= kSlowRatio) return g;
    const auto m = static_cast<Eigen::Index>(residual_steps_.size());
    Eigen::MatrixXd df(f.size(), m), dg(f.size(), m);
    for (Eigen::Index k = 0; k < m; ++k) {
      df.col(k) = residual_steps_[k];
      dg.col(k) = value_steps_[k];
    }
    const Eigen::VectorXd gamma = df.colPivHouseholderQr().solve(f);
    return g - dg * gamma;
  }

 private:
  static constexpr double kSlowRatio = 0.25;
  int depth_;
  Eigen::VectorXd previous_f_, previous_g_;
  std::vector<Eigen::VectorXd> residual_steps_, value_steps_;
};

}  // namespace

std::string join_problems(const std::vector<std::string>& problems) {
  std::string out;
  for (const std::string& line : problems) out += (out.empty() ? "" : "; ") + line;
  return out;
}

std::vector<std::string> validate(const TetMesh& mesh) { return mesh_problems(mesh); }

std::vector<std::string> validate(const TetMesh& mesh, std::span<const PositionConstraint> constraints,
                                  std::span<const NodalForce> forces) {
  std::vector<std::string> problems = mesh_problems(mesh);
  if (!problems.empty()) return problems;
  int part_count = 0;
  const std::vector<int> parts = connected_parts(mesh, part_count);
  return load_problems(mesh, parts, part_count, constraints, forces);
}

LameParameters lame_parameters(const Material& material) {
  const double e = material.youngs_modulus;
  const double nu = material.poisson_ratio;
  if (!(e > 0.0) || !std::isfinite(e) || !(nu > -1.0 && nu < 0.5)) {
    throw FemError("fem: invalid material (need E > 0 and -1 < nu < 0.5)");
  }
  return {e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))};
}

CorotationalSolver::CorotationalSolver(TetMesh rest_mesh, Material material)
    : mesh_(std::move(rest_mesh)), material_(material) {
  if (const auto problems = mesh_problems(mesh_); !problems.empty()) {
    throw FemError("fem: invalid tet mesh: " + join_problems(problems));
  }
  const LameParameters lame = lame_parameters(material_);
  lambda_ = lame.lambda;
  mu_ = lame.mu;
  part_of_vertex_ = connected_parts(mesh_, part_count_);

  rest_.resize(mesh_.tets.size());
  for (std::size_t i = 0; i < mesh_.tets.size(); ++i) {
    const Tet& t = mesh_.tets[i];
    Eigen::Matrix3d dm;
    for (int k = 0; k < 3; ++k) dm.col(k) = mesh_.vertices[t[k + 1]] - mesh_.vertices[t[0]];
    const Eigen::Matrix3d inv = dm.inverse();
    RestTet& r = rest_[i];
    for (int k = 0; k < 3; ++k) r.gradients[k + 1] = inv.row(k).transpose();
    r.gradients[0] = -(r.gradients[1] + r.gradients[2] + r.gradients[3]);
    r.volume = dm.determinant() / 6.0;
  }
  rotations_.assign(mesh_.tets.size(), Eigen::Matrix3d::Identity());

  // Pattern: the lower triangle of every tet's vertex blocks (which covers every vertex's
  // diagonal block, since every vertex is in a tet).
  using Triplet = Eigen::Triplet<double, int>;
  std::vector<Triplet> entries;
  entries.reserve(mesh_.tets.size() * 78);
  for (const Tet& t : mesh_.tets) {
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        if (t[a] < t[b]) continue;
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            const int row = 3 * t[a] + i, col = 3 * t[b] + j;
            if (row >= col) entries.emplace_back(row, col, 0.0);
          }
        }
      }
    }
  }
  const auto dofs = static_cast<Eigen::Index>(3 * mesh_.vertices.size());
  Eigen::SparseMatrix<double> lower(dofs, dofs);
  lower.setFromTriplets(entries.begin(), entries.end());
  lower.makeCompressed();

  auto slot = [&lower](int row, int col) {
    const int* begin = lower.innerIndexPtr() + lower.outerIndexPtr()[col];
    const int* end = lower.innerIndexPtr() + lower.outerIndexPtr()[col + 1];
    return static_cast<int>(std::lower_bound(begin, end, row) - lower.innerIndexPtr());
  };
  auto diagonal_slots = [&](int v, int* out) {
    for (int i = 0, k = 0; i < 3; ++i) {
      for (int j = 0; j <= i; ++j) out[k++] = slot(3 * v + i, 3 * v + j);
    }
  };
  tet_slots_.resize(mesh_.tets.size());
  tet_terms_.resize(mesh_.tets.size());
  for (std::size_t e_index = 0; e_index < mesh_.tets.size(); ++e_index) {
    const Tet& t = mesh_.tets[e_index];
    int* out = tet_slots_[e_index].data();
    for (int a = 0; a < 4; ++a, out += 6) diagonal_slots(t[a], out);
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        const int hi = std::max(t[a], t[b]), lo = std::min(t[a], t[b]);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) *out++ = slot(3 * hi + i, 3 * lo + j);
        }
      }
    }
  }
  vertex_slots_.resize(mesh_.vertices.size());
  for (std::size_t v = 0; v < mesh_.vertices.size(); ++v) {
    diagonal_slots(static_cast<int>(v), vertex_slots_[v].data());
  }
  rhs_.resize(dofs);

  // The order Eigen's LDL^T with AMD would take, and the permuted upper triangle it would copy
  // the system into: made here by the same expression from each entry's index, so each slot
  // can point where its entry lands and the factorization is the same to the bit.
  {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> amd;
    amd.analyzePattern(lower);
    order_ = amd.permutationP();
    order_inverse_ = amd.permutationPinv();
  }
  for (Eigen::Index k = 0; k < lower.nonZeros(); ++k) lower.valuePtr()[k] = static_cast<double>(k);
  matrix_.resize(dofs, dofs);
  matrix_.selfadjointView<Eigen::Upper>() = lower.selfadjointView<Eigen::Lower>().twistedBy(order_);
  std::vector<int> lands_at(static_cast<std::size_t>(lower.nonZeros()));
  for (Eigen::Index k = 0; k < matrix_.nonZeros(); ++k)
    lands_at[static_cast<std::size_t>(matrix_.valuePtr()[k])] = static_cast<int>(k);
  for (auto& slots : tet_slots_)
    for (int& s : slots) s = lands_at[static_cast<std::size_t>(s)];
  for (auto& slots : vertex_slots_)
    for (int& s : slots) s = lands_at[static_cast<std::size_t>(s)];
  ldlt_.analyzePattern(matrix_);
}

Eigen::Matrix3d CorotationalSolver::deformation_gradient(std::size_t tet,
                                                         std::span<const Vec3> positions) const {
  // F = Ds Dm^-1 = sum_a x_a g_a^T.
  Eigen::Matrix3d f = Eigen::Matrix3d::Zero();
  for (int a = 0; a < 4; ++a) f += positions[mesh_.tets[tet][a]] * rest_[tet].gradients[a].transpose();
  return f;
}

void CorotationalSolver::compute_rotations(std::span<const Vec3> positions) {
  parallel_for(mesh_.tets.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) rotations_[i] = polar_rotation(deformation_gradient(i, positions));
  });
}

void CorotationalSolver::assemble(std::span<const PositionConstraint> constraints,
                                  std::span<const NodalForce> forces) {
  // Each tet's 78 matrix entries and 4 force vectors side by side, then summed into the matrix
  // and the right-hand side in tet order, as one loop would: the same sums to the bit.
  const double rest_force_scale = 2.0 * mu_ + 3.0 * lambda_;
  parallel_for(mesh_.tets.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t e = begin; e < end; ++e) {
      const Tet& t = mesh_.tets[e];
      const double volume = rest_[e].volume;
      TetTerms& out = tet_terms_[e];
      // R K_ab R^T = V (mu (r_a.r_b) I + mu r_b r_a^T + lambda r_a r_b^T) with r = R g: the rotated
      // stiffness only needs the rotated gradients. R K_e X_e reduces to V (2 mu + 3 lambda) r_a.
      std::array<Vec3, 4> r;
      for (int a = 0; a < 4; ++a) {
        r[a] = rotations_[e] * rest_[e].gradients[a];
        out.forces[static_cast<std::size_t>(a)] = volume * rest_force_scale * r[a];
      }
      auto block = [&](int a, int b) {
        Eigen::Matrix3d k = mu_ * r[b] * r[a].transpose() + lambda_ * r[a] * r[b].transpose();
        k.diagonal().array() += mu_ * r[a].dot(r[b]);
        return Eigen::Matrix3d(volume * k);
      };
      double* entry = out.entries.data();
      for (int a = 0; a < 4; ++a) {
        const Eigen::Matrix3d k = block(a, a);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j <= i; ++j) *entry++ = k(i, j);
        }
      }
      for (int a = 0; a < 4; ++a) {
        for (int b = a + 1; b < 4; ++b) {
          // Entries (3 hi + i, 3 lo + j): block (a, b) when t[a] is the higher vertex, else its transpose.
          const Eigen::Matrix3d k = t[a] > t[b] ? block(a, b) : block(b, a);
          for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) *entry++ = k(i, j);
          }
        }
      }
    }
  });
  double* values = matrix_.valuePtr();
  std::fill(values, values + matrix_.nonZeros(), 0.0);
  rhs_.setZero();
  for (std::size_t e = 0; e < mesh_.tets.size(); ++e) {
    const Tet& t = mesh_.tets[e];
    const TetTerms& terms = tet_terms_[e];
    for (int a = 0; a < 4; ++a) rhs_.segment<3>(3 * t[a]) += terms.forces[static_cast<std::size_t>(a)];
    const int* slot = tet_slots_[e].data();
    for (const double entry : terms.entries) values[*slot++] += entry;
  }
  for (const PositionConstraint& c : constraints) {
    const Eigen::Matrix3d w = c.weight * direction_projector(c);
    const int* slot = vertex_slots_[c.vertex].data();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j <= i; ++j) values[*slot++] += w(i, j);
    }
    rhs_.segment<3>(3 * c.vertex) += w * c.target;
  }
  for (const NodalForce& f : forces) rhs_.segment<3>(3 * f.vertex) += f.force;
}

double CorotationalSolver::elastic_energy(std::span<const Vec3> positions) const {
  // Per tet V (mu eps:eps + lambda/2 tr(eps)^2) with eps = sym(R^T F) - I, the linear strain of
  // the unrotated displacement R^T x - X.
  double energy = 0.0;
  for (std::size_t e = 0; e < mesh_.tets.size(); ++e) {
    const Eigen::Matrix3d g = rotations_[e].transpose() * deformation_gradient(e, positions);
    const Eigen::Matrix3d eps = 0.5 * (g + g.transpose()) - Eigen::Matrix3d::Identity();
    energy += rest_[e].volume * (mu_ * eps.squaredNorm() + 0.5 * lambda_ * eps.trace() * eps.trace());
  }
  return energy;
}

CorotationalSolver::Energy CorotationalSolver::energy(std::span<const Vec3> positions,
                                                      std::span<const PositionConstraint> constraints,
                                                      std::span<const NodalForce> forces) {
  if (positions.size() != mesh_.vertices.size())
    throw FemError("fem: energy asked at " + std::to_string(positions.size()) + " positions for a mesh of " +
                   std::to_string(mesh_.vertices.size()) + " vertices");
  compute_rotations(positions);  // the energy is defined with R of the shape
  Energy e;
  e.elastic = elastic_energy(positions);
  e.total = e.elastic;
  for (const PositionConstraint& c : constraints) {
    const Vec3 r = positions[c.vertex] - c.target;
    e.total += 0.5 * c.weight * r.dot(direction_projector(c) * r);
  }
  for (const NodalForce& f : forces) e.total -= f.force.dot(positions[f.vertex] - mesh_.vertices[f.vertex]);
  return e;
}

SolveResult CorotationalSolver::solve(std::span<const PositionConstraint> constraints,
                                      std::span<const Vec3> warm_start, const SolveOptions& options,
                                      std::span<const NodalForce> forces) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = mesh_.vertices.size();
  if (const auto problems = load_problems(mesh_, part_of_vertex_, part_count_, constraints, forces);
      !problems.empty()) {
    throw FemError("fem: invalid constraints: " + join_problems(problems));
  }
  if (!warm_start.empty() && warm_start.size() != n) {
    throw FemError("fem: warm start has " + std::to_string(warm_start.size()) +
                   " positions for a mesh of " + std::to_string(n) + " vertices");
  }

  SolveResult result;
  result.message = "reached the outer iteration limit";
  // x_k, the shape the rotations come from, and G(x_k), the solve with those rotations.
  std::vector<Vec3> input = warm_start.empty() ? mesh_.vertices
                                               : std::vector<Vec3>(warm_start.begin(), warm_start.end());
  std::vector<Vec3> solved = input;
  Anderson anderson(options.anderson_depth);
  while (result.outer_iterations < options.max_outer_iterations) {
    compute_rotations(input);
    assemble(constraints, forces);
    ldlt_.factorize(matrix_);
    const Eigen::VectorXd& d = ldlt_.vectorD();
    if (ldlt_.info() != Eigen::Success || !d.allFinite() ||
        d.minCoeff() <= kSingularPivotRatio * d.cwiseAbs().maxCoeff()) {
      throw FemError("fem: the system is singular (factorization found a zero pivot)");
    }
    flat(solved) = order_inverse_ * ldlt_.solve(order_ * rhs_);
    ++result.outer_iterations;
    double update = 0.0;
    for (std::size_t v = 0; v < n; ++v) update = std::max(update, (solved[v] - input[v]).norm());
    result.last_update_m = update;
    if (update < options.tolerance_m) {
      result.converged = true;
      result.message = "converged";
      break;
    }
    flat(input) = anderson.next(flat(input), flat(solved));
  }
  result.positions = std::move(solved);
  result.milliseconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb::fem
