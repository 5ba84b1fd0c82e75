#include "pipeline/bend_search.h"

#include <chrono>
#include <cmath>

#include "geometry/parallel.h"
#include "geometry/rigid_fit.h"
#include "reconstruction/coverage.h"
#include "stick_template/surface.h"

namespace sb {

std::vector<std::int32_t> camera_facing(const StickTemplate& stick, const std::vector<Vec3>& shape,
                                        const std::vector<std::int32_t>& vertices) {
  std::vector<std::int32_t> seen;
  const std::vector<Vec3> normals = vertex_normals({shape, stick.surface.triangles});
  for (const std::int32_t v : vertices) {
    const auto i = static_cast<std::size_t>(v);
    if (normals[i].dot(shape[i]) < 0) seen.push_back(v);
  }
  return seen;
}

RigidPose straight_pose_of(const StickTemplate& stick, const std::vector<Vec3>& shape) {
  const RigidPose whole = fit_rigid(stick.surface.vertices, shape);
  const Eigen::Matrix3d blade = fit_rigid(stick.surface.vertices, shape, stick.labels.blade_vertices).rotation;
  const Vec3 d = stick.labels.axis_direction.normalized();
  return with_rotation(with_axis_onto(blade, d, whole.rotation * d), stick.surface.vertices, shape);
}

BendSearchResult search_bend(const StickTemplate& stick, const std::vector<Vec3>& shape, const std::vector<Vec3>& cloud,
                             const BendSearchOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  BendSearchResult out;
  out.shape = shape;
  if (options.scales.empty() || options.reaches.empty() || shape.size() != stick.surface.vertices.size()) return out;

  // The straight template posed as the shape is: the shape's bend is what is left, scaled about
  // that pose.
  const RigidPose straight_pose = straight_pose_of(stick, shape);
  std::vector<Vec3> unbent(shape.size());
  for (std::size_t i = 0; i < shape.size(); ++i) unbent[i] = straight_pose.apply(stick.surface.vertices[i]);

  const CloudCoverage coverage(cloud);
  // The coverage fit turns the shaft but does not roll it: a roll of the shaft's camera-facing
  // vertices is nearly free, and followed the bend away from the blade (12 to 17 degrees at a
  // slap shot's peak) once the offsets took the blade's roll.
  const Vec3 shaft_direction = straight_pose.rotation * stick.labels.axis_direction.normalized();
  // Only the side the cameras see can be covered (camera 0 at the origin, camera 1 beside it):
  // with the far side in the fit its vertices pair with the near side's points and pull the
  // shape toward the camera.
  const std::vector<std::int32_t> seen = camera_facing(stick, shape, stick.labels.shaft_vertices);
  out.seen_vertices = seen.size();
  // The shape as it is keeps ICP's pose (which uses the blade and every point); a candidate
  // that covers more takes the coverage fit's.
  const auto bent_by = [&](double scale) {
    std::vector<Vec3> candidate(shape.size());
    for (std::size_t i = 0; i < shape.size(); ++i) candidate[i] = unbent[i] + scale * (shape[i] - unbent[i]);
    return candidate;
  };
  // The shape as it is (first) and the candidates, fitted side by side, then chosen in the
  // order of `scales`.
  std::vector<CloudCoverage::Fit> fits(options.scales.size() + 1);
  parallel_for(
      fits.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t k = begin; k < end; ++k) {
          if (k == 0)
            fits[0] = coverage.fit(shape, seen, options.reaches, &shaft_direction);
          else if (options.scales[k - 1] != 1)
            fits[k] = coverage.fit(bent_by(options.scales[k - 1]), seen, options.reaches, &shaft_direction);
        }
      },
      1);
  out.covered = fits[0].covered;
  out.score = fits[0].score;
  for (const CloudCoverage::Fit& fit : fits) out.candidate_scores.push_back(fit.score);
  for (std::size_t k = 0; k < options.scales.size(); ++k) {
    const double scale = options.scales[k];
    const CloudCoverage::Fit& fit = fits[k + 1];
    if (scale == 1 || fit.score <= out.score) continue;  // on a tie the shape as it is
    out.scale = scale;
    out.covered = fit.covered;
    out.score = fit.score;
    const std::vector<Vec3> candidate = bent_by(scale);
    for (std::size_t i = 0; i < shape.size(); ++i) out.shape[i] = fit.pose.apply(candidate[i]);
  }
  out.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sb
