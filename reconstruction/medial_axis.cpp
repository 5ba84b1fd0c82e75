#include "reconstruction/medial_axis.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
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

namespace detail {

SliceRange slice_range(double shaft_length, const MedialAxisOptions& o) {
  SliceRange range;
  range.s0 = o.start_margin;
  range.s1 = shaft_length - o.end_margin;
  range.length = o.slice_length;
  if (!(range.s1 > range.s0) || !(o.slice_length > 0))
    range.failure = "medial axis: the shaft is shorter than its margins";
  else
    range.count = static_cast<std::size_t>(std::ceil((range.s1 - range.s0) / o.slice_length));
  return range;
}

}  // namespace detail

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
  const detail::SliceRange range = detail::slice_range(shaft_length, o);
  if (!range.failure.empty()) return done(range.failure);
  const double s0 = range.s0, s1 = range.s1;
  const std::size_t slice_count = range.count;
  std::vector<std::vector<const MedialSample*>> slices(slice_count);
  for (const MedialSample& m : samples) {
    if (!std::isfinite(m.s) || !m.point.allFinite() || !m.normal.allFinite() || !std::isfinite(m.depth) ||
        !m.prior.allFinite() || m.s < s0 || m.s >= s1)
      continue;
    slices[std::min(slice_count - 1, static_cast<std::size_t>((m.s - s0) / o.slice_length))].push_back(&m);
  }
  std::vector<MedialSlice> fitted;
  for (std::size_t k = 0; k < slice_count; ++k) {
    MedialSlice slice;
    slice.s = range.centre(k);
    slice.count = slices[k].size();
    if (slice.count > 0) {
      const SliceFit fit = fit_slice(slices[k], o.prior_weight);
      slice.point = fit.point;
      slice.spread = fit.spread;
    }
    fitted.push_back(slice);
  }
  result = keep_slices(std::move(fitted), o);
  result.wall_ms = ms_since(start);
  return result;
}

MedialAxisResult keep_slices(std::vector<MedialSlice> slices, const MedialAxisOptions& o) {
  MedialAxisResult result;
  for (MedialSlice& slice : slices) {
    slice.kept = slice.count >= o.min_slice_points && slice.spread <= o.max_slice_spread;
    if (slice.kept) {
      result.s.push_back(slice.s);
      result.points.push_back(slice.point);
    } else {
      ++result.dropped_slices;
    }
  }
  result.slices = std::move(slices);
  if (result.points.size() < o.min_slices)
    result.failure = "medial axis: " + std::to_string(result.points.size()) + " usable slices, fewer than " +
                     std::to_string(o.min_slices);
  result.ok = result.failure.empty();
  return result;
}

Vec3 barycentric(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e0 = b - a, e1 = c - a, r = q - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = r.dot(e0), d21 = r.dot(e1);
  const double det = d00 * d11 - d01 * d01;
  if (!(std::abs(det) > 0)) return Vec3(1, 0, 0);
  const double v = (d11 * d20 - d01 * d21) / det, w = (d00 * d21 - d01 * d20) / det;
  return Vec3(1 - v - w, v, w);
}

std::vector<MedialSample> medial_samples(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                         const std::vector<Triangle>& triangles, const std::vector<Vec3>& positions,
                                         const std::vector<double>& axial_s, const std::vector<Vec3>& offsets) {
  std::vector<MedialSample> samples(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& q = surface[i];
    const Triangle& t = triangles[static_cast<std::size_t>(q.triangle)];
    const auto v = [&](int k) { return static_cast<std::size_t>(t[static_cast<std::size_t>(k)]); };
    const Vec3 w = barycentric(q.point, positions[v(0)], positions[v(1)], positions[v(2)]);
    const Vec3 offset = w[0] * offsets[v(0)] + w[1] * offsets[v(1)] + w[2] * offsets[v(2)];
    MedialSample& m = samples[i];
    m.s = w[0] * axial_s[v(0)] + w[1] * axial_s[v(1)] + w[2] * axial_s[v(2)];
    m.point = points[i];
    m.normal = q.normal;
    m.depth = q.normal.dot(offset);
    m.prior = m.point - offset;
  }
  return samples;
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

MedialAxisStage::MedialAxisStage(MedialShape shape, SurfacePruneOptions prune, MedialAxisOptions medial)
    : shape_(std::move(shape)), prune_(prune), medial_(medial) {
  if (const std::string problem = detail::slice_range(shape_.shaft_length, medial_).failure; !problem.empty())
    throw std::invalid_argument(problem);
}

void MedialAxisStage::check_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) const {
  if (shape.vertices.size() != shape_.axial_s.size() || offsets.size() != shape_.axial_s.size())
    throw std::invalid_argument("medial axis: the shape or its offsets are not the template's vertices");
}

CpuMedialAxis::CpuMedialAxis(MedialShape shape, SurfacePruneOptions prune, MedialAxisOptions medial)
    : MedialAxisStage(std::move(shape), prune, medial) {}

void CpuMedialAxis::set_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) {
  check_shape(shape, offsets);
  closest_.set_surface(shape);
  offsets_ = offsets;
}

MedialStageResult CpuMedialAxis::run(const PointCloud& cloud, DeviceCloud*) {
  MedialStageResult result;
  result.prune = SurfacePrune(closest_, prune_).run(cloud, RigidPose{});
  if (!result.prune.ok) return result;
  const auto start = detail::Clock::now();
  const SurfaceModel& shape = closest_.model();
  const std::vector<MedialSample> samples = medial_samples(result.prune.cloud.points, result.prune.surface,
                                                           shape.triangles, shape.vertices, shape_.axial_s, offsets_);
  result.medial = slice_medial_axis(samples, shape_.shaft_length, medial_);
  result.medial.wall_ms = ms_since(start);  // the samples' time too
  return result;
}

}  // namespace sb
