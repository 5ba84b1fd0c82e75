// nanoflann's view of a vertex list, for the CPU stages that look up nearest vertices (private
// to reconstruction/*.cpp).
#pragma once

#include <nanoflann.hpp>

#include <cstdint>
#include <vector>

#include "geometry/types.h"

namespace sb {

struct VertexCloud {
  const std::vector<Vec3>* vertices;
  std::size_t kdtree_get_point_count() const { return vertices->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*vertices)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using VertexTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexCloud>, VertexCloud, 3,
                                                        std::uint32_t>;

}  // namespace sb
