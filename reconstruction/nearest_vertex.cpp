#include "reconstruction/nearest_vertex.h"

#include "reconstruction/vertex_kdtree.h"

#include <chrono>

namespace sb {

NearestVertexResult CpuNearestVertex::run(const std::vector<Vec3>& points, const std::vector<Vec3>& template_vertices) {
  const auto start = std::chrono::steady_clock::now();
  NearestVertexResult result;
  result.nearest.resize(points.size());
  if (!template_vertices.empty()) {
    const VertexCloud cloud{&template_vertices};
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
