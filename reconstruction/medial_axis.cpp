#include "reconstruction/medial_axis.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Cholesky>

#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {
namespace {

// The least-squares axis point of a slice's planes, with the weak prior; planes whose residual
// is far above the slice's median are trimmed once.
struct SliceFit {
  Vec3 point = Vec3::Zero();
  double spread = 0;
};
SliceFit fit_slice(const std::vector<const MedialSample*>& samples, double prior_weight) {
  const auto solve = [&](const std::vector<bool>& use) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Vec3 b = Vec3::Zero();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!use[i]) continue;
      const MedialSample& m = *samples[i];
      a += m.normal * m.normal.transpose() + prior_weight * Eigen::Matrix3d::Identity();
      b += m.normal * (m.normal.dot(m.point) - m.depth) + prior_weight * m.prior;
    }
    return Vec3(a.ldlt().solve(b));
  };
  const auto residuals = [&](const Vec3& c) {
    std::vector<double> r;
    for (const MedialSample* m : samples) r.push_back(std::abs(m->normal.dot(m->point - c) - m->depth));
    return r;
  };
  std::vector<bool> use(samples.size(), true);
  Vec3 c = solve(use);
  std::vector<double> r = residuals(c);
  const double cut = 3.0 * std::max(median(r), 1e-4);
  for (std::size_t i = 0; i < r.size(); ++i) use[i] = r[i] <= cut;
  c = solve(use);
  return {c, median(residuals(c))};
}

}  // namespace

MedialAxisResult slice_medial_axis(const std::vector<MedialSample>& samples, double shaft_length,
                                   const MedialAxisOptions& o) {
  const auto start = detail::Clock::now();
  MedialAxisResult result;
  const auto done = [&](std::string failure) {
    result.failure = std::move(failure);
    result.ok = result.failure.empty();
    result.wall_ms = ms_since(start);
    return result;
  };
  if (samples.empty()) return done("medial axis: no shaft points");
  const double s0 = o.start_margin, s1 = shaft_length - o.end_margin;
  if (!(s1 > s0) || !(o.slice_length > 0)) return done("medial axis: the shaft is shorter than its margins");
  const auto slice_count = static_cast<std::size_t>(std::ceil((s1 - s0) / o.slice_length));
  std::vector<std::vector<const MedialSample*>> slices(slice_count);
  for (const MedialSample& m : samples) {
    if (!std::isfinite(m.s) || !m.point.allFinite() || !m.normal.allFinite() || !std::isfinite(m.depth) ||
        !m.prior.allFinite() || m.s < s0 || m.s >= s1)
      continue;
    slices[std::min(slice_count - 1, static_cast<std::size_t>((m.s - s0) / o.slice_length))].push_back(&m);
  }
  for (std::size_t k = 0; k < slice_count; ++k) {
    MedialSlice slice;
    slice.s = s0 + (static_cast<double>(k) + 0.5) * o.slice_length;
    slice.count = slices[k].size();
    if (slice.count > 0) {
      const SliceFit fit = fit_slice(slices[k], o.prior_weight);
      slice.point = fit.point;
      slice.spread = fit.spread;
    }
    slice.kept = slice.count >= o.min_slice_points && slice.spread <= o.max_slice_spread;
    if (slice.kept) {
      result.s.push_back(slice.s);
      result.points.push_back(slice.point);
    } else {
      ++result.dropped_slices;
    }
    result.slices.push_back(slice);
  }
  if (result.points.size() < o.min_slices) {
    return done("medial axis: " + std::to_string(result.points.size()) + " usable slices, fewer than " +
                std::to_string(o.min_slices));
  }
  return done("");
}

MedialAxisResult compute_medial_axis(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                     const RigidPose& pose, const ShaftAxis& axis, const MedialAxisOptions& o) {
  if (points.size() != surface.size()) {
    MedialAxisResult result;
    result.failure = "medial axis: points and surface points differ in number";
    return result;
  }
  const Vec3 d = axis.direction.normalized();
  const RigidPose to_template = pose.inverse();
  std::vector<MedialSample> samples;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || surface[i].triangle < 0) continue;
    const Vec3& q = surface[i].point;
    const Vec3 offset = (q - axis.origin) - ((q - axis.origin).dot(d)) * d;  // from the axis, template frame
    samples.push_back({(to_template.apply(points[i]) - axis.origin).dot(d), points[i], pose.rotation * surface[i].normal,
                       surface[i].normal.dot(offset), points[i] - pose.rotation * offset});
  }
  return slice_medial_axis(samples, axis.length, o);
}

}  // namespace sb
