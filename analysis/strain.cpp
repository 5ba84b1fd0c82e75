#include "analysis/strain.h"

#include <Eigen/LU>

#include <cmath>

#include "geometry/parallel.h"
#include "geometry/rigid_fit.h"

namespace sb {

std::vector<double> equivalent_strain(const TetMesh& rest, const std::vector<Vec3>& positions) {
  std::vector<double> out(rest.tets.size());
  parallel_for(rest.tets.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Tet& t = rest.tets[i];
      Eigen::Matrix3d dm, ds;
      for (int k = 0; k < 3; ++k) {
        const auto a = static_cast<std::size_t>(t[0]), b = static_cast<std::size_t>(t[static_cast<std::size_t>(k + 1)]);
        dm.col(k) = rest.vertices[b] - rest.vertices[a];
        ds.col(k) = positions[b] - positions[a];
      }
      const Eigen::Matrix3d f = ds * dm.inverse();
      const Eigen::Matrix3d s = polar_rotation(f).transpose() * f;
      const Eigen::Matrix3d e = 0.5 * (s + s.transpose()) - Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d dev = e - (e.trace() / 3.0) * Eigen::Matrix3d::Identity();
      out[i] = std::sqrt(2.0 / 3.0 * dev.squaredNorm());
    }
  });
  return out;
}

}  // namespace sb
