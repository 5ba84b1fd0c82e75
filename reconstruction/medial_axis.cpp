#include "reconstruction/medial_axis.h"

#include <algorithm>
#include <cmath>

#include "reconstruction/internal.h"

namespace sb {
namespace {

double median(std::vector<double> v) {
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
  const double hi = v[n / 2];
  if (n % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2)));
}

}  // namespace

MedialAxisResult compute_medial_axis(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                     const RigidPose& pose, const ShaftAxis& axis, const MedialAxisOptions& o) {
  const auto start = detail::Clock::now();
  MedialAxisResult result;
  const auto done = [&](std::string failure) {
    result.failure = std::move(failure);
    result.ok = result.failure.empty();
    result.wall_ms = detail::ms_since(start);
    return result;
  };
  if (points.size() != surface.size()) return done("medial axis: points and surface points differ in number");
  if (points.empty()) return done("medial axis: no shaft points");
  const Vec3 d = axis.direction.normalized();
  const double s0 = o.start_margin, s1 = axis.length - o.end_margin;
  if (!(s1 > s0) || !(o.slice_length > 0)) return done("medial axis: the shaft is shorter than its margins");
  const auto slice_count = static_cast<std::size_t>(std::ceil((s1 - s0) / o.slice_length));
  std::vector<std::vector<Vec3>> slices(slice_count);
  const RigidPose to_template = pose.inverse();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || surface[i].triangle < 0) continue;
    const double s = (to_template.apply(points[i]) - axis.origin).dot(d);
    if (s < s0 || s >= s1) continue;
    const Vec3& q = surface[i].point;
    const Vec3 offset = (q - axis.origin) - ((q - axis.origin).dot(d)) * d;  // from the axis, template frame
    slices[static_cast<std::size_t>((s - s0) / o.slice_length)].push_back(points[i] - pose.rotation * offset);
  }
  for (std::size_t k = 0; k < slice_count; ++k) {
    MedialSlice slice;
    slice.s = s0 + (static_cast<double>(k) + 0.5) * o.slice_length;
    slice.count = slices[k].size();
    if (slice.count > 0) {
      std::vector<double> c[3];
      for (const Vec3& p : slices[k])
        for (int j = 0; j < 3; ++j) c[j].push_back(p[j]);
      slice.point = Vec3(median(c[0]), median(c[1]), median(c[2]));
      std::vector<double> dist;
      for (const Vec3& p : slices[k]) dist.push_back((p - slice.point).norm());
      slice.spread = median(dist);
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

}  // namespace sb
