#include "analysis/bend_angles.h"

#include <numbers>
#include <stdexcept>

namespace sb {

BendAngles bend_angles(const StickTemplate& stick, const std::vector<Vec3>& positions) {
  const std::vector<MarkerFrame>& markers = stick.labels.markers;
  if (markers.size() < 3) throw std::invalid_argument("bend angles need marker frames A, B and C");
  const std::vector<Vec3>& rest = stick.surface.vertices;
  const auto angle_deg = [&](const MarkerFrame& a, const MarkerFrame& b) {
    return bend_angle(marker_frame_rotation(a, rest), marker_frame_rotation(b, rest), marker_frame_rotation(a, positions),
                      marker_frame_rotation(b, positions)) *
           180 / std::numbers::pi;
  };
  return {angle_deg(markers[0], markers[1]), angle_deg(markers[0], markers[2])};
}

}  // namespace sb
