#include "reconstruction/coverage.h"

#include "geometry/rigid_fit.h"
#include "reconstruction/vertex_kdtree.h"

namespace sb {

struct CloudCoverage::Tree {
  VertexCloud adaptor;
  VertexTree index;
  explicit Tree(const std::vector<Vec3>* points)
      : adaptor{points}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

CloudCoverage::CloudCoverage(std::vector<Vec3> cloud) : cloud_(std::move(cloud)), tree_(std::make_unique<Tree>(&cloud_)) {}

CloudCoverage::~CloudCoverage() = default;

const Vec3* CloudCoverage::nearest(const Vec3& p, double reach, double* distance2) const {
  if (cloud_.empty()) return nullptr;
  std::uint32_t index = 0;
  double d2 = 0;
  tree_->index.knnSearch(p.data(), 1, &index, &d2);
  if (distance2) *distance2 = d2;
  return d2 <= reach * reach ? &cloud_[index] : nullptr;
}

CloudCoverage::Fit CloudCoverage::fit(const std::vector<Vec3>& shape, const std::vector<std::int32_t>& vertices,
                                      const std::vector<double>& reaches) const {
  Fit out;
  std::vector<Vec3> from, to;
  for (const double reach : reaches) {
    from.clear();
    to.clear();
    for (const std::int32_t v : vertices) {
      const Vec3 p = out.pose.apply(shape[static_cast<std::size_t>(v)]);
      if (const Vec3* q = nearest(p, reach)) {
        from.push_back(p);
        to.push_back(*q);
      }
    }
    out.pose = fit_rigid(from, to) * out.pose;
  }
  if (!reaches.empty()) {
    const double r2 = reaches.back() * reaches.back();
    for (const std::int32_t v : vertices) {
      double d2 = 0;
      if (nearest(out.pose.apply(shape[static_cast<std::size_t>(v)]), reaches.back(), &d2)) {
        ++out.covered;
        out.score += 1 - d2 / r2;
      }
    }
  }
  return out;
}

}  // namespace sb
