#include "reconstruction/nearest_vertex.h"

#include <nanoflann.hpp>

#include <chrono>

namespace sb {
namespace {

// nanoflann's view of the template vertices.
struct VertexCloud {
  const std::vector<Vec3>& vertices;
  std::size_t kdtree_get_point_count() const { return vertices.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return vertices[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using VertexTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexCloud>, VertexCloud, 3,
                                                        std::uint32_t>;

}  // namespace

NearestVertexResult CpuNearestVertex::run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) {
  const auto start = std::chrono::steady_clock::now();
  NearestVertexResult result;
  result.nearest.resize(points.size());
  if (!template_vertices.empty()) {
    const VertexCloud cloud{template_vertices};
    const VertexTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    for (std::size_t i = 0; i < points.size(); ++i) {
      std::uint32_t index = 0;
      double squared_distance = 0.0;
      tree.knnSearch(points[i].data(), 1, &index, &squared_distance);
      result.nearest[i] = {static_cast<std::int32_t>(index), static_cast<float>(squared_distance)};
    }
  }
  result.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb
