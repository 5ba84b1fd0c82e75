#include "fem_gpu/coarse_level.h"

#include "geometry/rigid_fit.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <string>

namespace sb::fem {
namespace {

// Splits `indices` into `count` groups of nearly equal size by recursive bisection across the
// longest side of their bounding box (ties by index, so the result is deterministic).
void bisect(const std::vector<Vec3>& points, std::vector<std::uint32_t> indices, std::size_t count,
            std::vector<std::vector<std::uint32_t>>& groups) {
  if (count <= 1) {
    std::sort(indices.begin(), indices.end());
    groups.push_back(std::move(indices));
    return;
  }
  Vec3 low = points[indices[0]], high = low;
  for (std::uint32_t i : indices) {
    low = low.cwiseMin(points[i]);
    high = high.cwiseMax(points[i]);
  }
  Eigen::Index axis = 0;
  (high - low).maxCoeff(&axis);
  std::sort(indices.begin(), indices.end(), [&](std::uint32_t a, std::uint32_t b) {
    return points[a][axis] != points[b][axis] ? points[a][axis] < points[b][axis] : a < b;
  });
  const std::size_t left_count = count / 2, split = indices.size() * left_count / count;
  bisect(points, std::vector<std::uint32_t>(indices.begin(), indices.begin() + static_cast<std::ptrdiff_t>(split)),
         left_count, groups);
  bisect(points, std::vector<std::uint32_t>(indices.begin() + static_cast<std::ptrdiff_t>(split), indices.end()),
         count - left_count, groups);
}

Eigen::Matrix3d cross_matrix(const Vec3& d) {
  Eigen::Matrix3d m;
  m << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
  return m;
}

}  // namespace

CoarseLevel::CoarseLevel(const TetMesh& rest, std::size_t count) {
  const std::size_t n = rest.vertices.size();
  aggregate_of_.assign(n, 0);
  if (count == 0) return;
  std::vector<std::uint32_t> all(n);
  for (std::size_t v = 0; v < n; ++v) all[v] = static_cast<std::uint32_t>(v);
  std::vector<std::vector<std::uint32_t>> groups;
  bisect(rest.vertices, std::move(all), count, groups);
  offsets_.push_back(0);
  for (std::size_t a = 0; a < groups.size(); ++a) {
    for (std::uint32_t v : groups[a]) {
      members_.push_back(v);
      aggregate_of_[v] = static_cast<std::uint32_t>(a);
    }
    offsets_.push_back(static_cast<std::uint32_t>(members_.size()));
  }
}

std::vector<std::uint32_t> CoarseLevel::gpu_map() const {
  std::vector<std::uint32_t> map(offsets_);
  map.insert(map.end(), members_.begin(), members_.end());
  map.insert(map.end(), aggregate_of_.begin(), aggregate_of_.end());
  return map;
}

std::vector<Vec3> CoarseLevel::centres(std::span<const Vec3> positions) const {
  std::vector<Vec3> centre(aggregate_count(), Vec3::Zero());
  for (std::size_t a = 0; a < centre.size(); ++a) {
    for (std::uint32_t k = offsets_[a]; k < offsets_[a + 1]; ++k) centre[a] += positions[members_[k]];
    centre[a] /= static_cast<double>(offsets_[a + 1] - offsets_[a]);
  }
  return centre;
}

std::vector<std::array<float, 4>> CoarseLevel::basis(std::span<const Vec3> positions) const {
  const std::vector<Vec3> centre = centres(positions);
  std::vector<std::array<float, 4>> out(positions.size());
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Vec3 d = positions[v] - centre[aggregate_of_[v]];
    out[v] = {static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()), 0.0f};
  }
  return out;
}

std::vector<Eigen::Matrix3d> CoarseLevel::rotations(std::span<const Vec3> from, std::span<const Vec3> to) const {
  const std::vector<Vec3> from_centre = centres(from), to_centre = centres(to);
  std::vector<Eigen::Matrix3d> out(aggregate_count());
  for (std::size_t a = 0; a < out.size(); ++a) {
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (std::uint32_t k = offsets_[a]; k < offsets_[a + 1]; ++k) {
      covariance += (to[members_[k]] - to_centre[a]) * (from[members_[k]] - from_centre[a]).transpose();
    }
    out[a] = polar_rotation(covariance);
  }
  return out;
}

std::vector<std::array<float, 4>> CoarseLevel::factor(const TetMesh& rest, std::span<const Vec3> positions,
                                                      std::span<const Eigen::Matrix3d> constraint_matrix,
                                                      const LameParameters& lame) const {
  const std::size_t m = aggregate_count(), n = rest.vertices.size();
  const std::vector<Vec3> centre = centres(positions);
  // Z's rows at vertex v: [I, -[d]x] (translation t and rotation w move v by t + w x d).
  std::vector<Eigen::Matrix<double, 3, 6>> z(n);
  for (std::size_t v = 0; v < n; ++v) z[v] << Eigen::Matrix3d::Identity(), -cross_matrix(positions[v] - centre[aggregate_of_[v]]);
  const auto dim = static_cast<Eigen::Index>(6 * m);
  Eigen::MatrixXd coarse = Eigen::MatrixXd::Zero(dim, dim);
  for (const Tet& tet : rest.tets) {
    Eigen::Matrix3d dm, ds;
    for (int k = 0; k < 3; ++k) {
      dm.col(k) = rest.vertices[tet[k + 1]] - rest.vertices[tet[0]];
      ds.col(k) = positions[tet[k + 1]] - positions[tet[0]];
    }
    const Eigen::Matrix3d inverse = dm.inverse(), rot = polar_rotation(ds * inverse);
    const double volume = dm.determinant() / 6.0;
    std::array<Vec3, 4> g;
    for (int k = 0; k < 3; ++k) g[k + 1] = inverse.row(k).transpose();
    g[0] = -(g[1] + g[2] + g[3]);
    for (int a = 0; a < 4; ++a) {
      const Eigen::Matrix<double, 6, 3> za = z[tet[a]].transpose() * rot;
      for (int b = 0; b < 4; ++b) {  // R K_ab R^T, K_ab as the CPU reference's
        const Eigen::Matrix3d kab =
            volume * (lame.mu * g[a].dot(g[b]) * Eigen::Matrix3d::Identity() + lame.mu * g[b] * g[a].transpose() +
                      lame.lambda * g[a] * g[b].transpose());
        coarse.block<6, 6>(6 * aggregate_of_[tet[a]], 6 * aggregate_of_[tet[b]]) +=
            za * kab * (rot.transpose() * z[tet[b]]);
      }
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    coarse.block<6, 6>(6 * aggregate_of_[v], 6 * aggregate_of_[v]) += z[v].transpose() * constraint_matrix[v] * z[v];
  }
  // Cholesky (blocked in Eigen, where LDLT is not): C is symmetric positive definite unless an
  // aggregate's modes are degenerate.
  const Eigen::LLT<Eigen::MatrixXd> llt(coarse);
  if (llt.info() != Eigen::Success) {
    throw FemError("fem gpu: the coarse matrix Z^T K Z is not positive definite (an aggregate of collinear "
                   "vertices?); use fewer coarse_aggregates or 0");
  }
  const Eigen::MatrixXd inverse = llt.solve(Eigen::MatrixXd::Identity(dim, dim));
  const std::size_t blocks = 2 * m;
  std::vector<std::array<float, 4>> out(4 * blocks * blocks, {0, 0, 0, 0});
  for (std::size_t row = 0; row < blocks; ++row) {
    for (std::size_t col = 0; col < blocks; ++col) {
      for (std::size_t c = 0; c < 3; ++c) {
        for (std::size_t r = 0; r < 3; ++r) {
          out[4 * (row * blocks + col) + c][r] = static_cast<float>(
              inverse(static_cast<Eigen::Index>(3 * row + r), static_cast<Eigen::Index>(3 * col + c)));
        }
      }
    }
  }
  return out;
}

}  // namespace sb::fem
