#include "reconstruction/coverage.h"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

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

namespace {

// nanoflann's result set for the nearest point within a reach: the tree's search starts with
// the reach as its bound, so it leaves out every branch beyond it (where a plain nearest-point
// search goes on until it finds one). Nearer replaces, as nanoflann's own k = 1 set does, so
// the point found is the same.
class NearestWithin {
 public:
  explicit NearestWithin(double reach2) : worst_(std::nextafter(reach2, std::numeric_limits<double>::infinity())) {}
  bool full() const { return true; }
  double worstDist() const { return worst_; }
  bool addPoint(double d2, std::uint32_t index) {
    if (d2 < worst_) {
      worst_ = d2;
      index_ = index;
    }
    return true;
  }
  bool found() const { return index_ != kNone; }
  std::uint32_t index() const { return index_; }

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  double worst_;
  std::uint32_t index_ = kNone;
};

}  // namespace

std::pair<const Vec3*, double> CloudCoverage::nearest_within(const Vec3& p, double reach) const {
  if (cloud_.empty()) return {nullptr, 0};
  NearestWithin near(reach * reach);
  tree_->index.findNeighbors(near, p.data(), nanoflann::SearchParams());
  if (!near.found()) return {nullptr, 0};
  return {&cloud_[near.index()], near.worstDist()};
}

std::size_t CloudCoverage::covered(const std::vector<Vec3>& shape, const std::vector<std::int32_t>& vertices,
                                   double reach) const {
  std::size_t n = 0;
  for (const std::int32_t v : vertices) n += nearest_within(shape[static_cast<std::size_t>(v)], reach).first != nullptr;
  return n;
}

CloudCoverage::Fit CloudCoverage::fit(const std::vector<Vec3>& shape, const std::vector<std::int32_t>& vertices,
                                      const std::vector<double>& reaches, const Vec3* no_roll_about) const {
  Fit out;
  std::vector<Vec3> from, to;
  for (const double reach : reaches) {
    from.clear();
    to.clear();
    for (const std::int32_t v : vertices) {
      const Vec3 p = out.pose.apply(shape[static_cast<std::size_t>(v)]);
      if (const Vec3* q = nearest_within(p, reach).first) {
        from.push_back(p);
        to.push_back(*q);
      }
    }
    RigidPose step = fit_rigid(from, to);
    if (no_roll_about && from.size() >= 3) {
      const Vec3 axis = out.pose.rotation * *no_roll_about;
      step = with_rotation(with_axis_onto(Eigen::Matrix3d::Identity(), axis, step.rotation * axis), from, to);
    }
    out.pose = step * out.pose;
  }
  if (!reaches.empty()) {
    const double r2 = reaches.back() * reaches.back();
    for (const std::int32_t v : vertices) {
      const auto [point, d2] = nearest_within(out.pose.apply(shape[static_cast<std::size_t>(v)]), reaches.back());
      if (point) {
        ++out.covered;
        out.score += 1 - d2 / r2;
      }
    }
  }
  return out;
}

}  // namespace sb
