#include <stdexcept>

#include "compute_shaders/curve_ransac.h"
#include "compute_shaders/medial_axis.h"
#include "embedded_shaders.h"
#include "geometry/stats.h"
#include "reconstruction/internal.h"
#include "reconstruction/medial_axis.h"
#include "runtime/batch.h"

namespace sb {

using detail::Clock;

GpuMedialAxis::GpuMedialAxis(gpu::Context& context, MedialShape shape, SurfacePruneOptions prune, MedialAxisOptions medial,
                             GpuCurveRansac* curve)
    : MedialAxisStage(std::move(shape), prune, medial), context_(context), closest_(context),
      sample_(context, {shaders::medial_sample(), MEDIAL_BINDING_COUNT, sizeof(MedialPush), MEDIAL_WORKGROUP}),
      slice_(context, {shaders::medial_slice(), MEDIAL_BINDING_COUNT, sizeof(MedialPush), MEDIAL_WORKGROUP}),
      curve_input_(context, {shaders::medial_curve_input(), MEDIAL_BINDING_COUNT, sizeof(MedialPush), MEDIAL_WORKGROUP}),
      curve_(curve) {}

void GpuMedialAxis::set_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) {
  check_shape(shape, offsets);
  closest_.set_surface(shape);
  offsets_ = detail::to_dvec4s(offsets);
  for (std::size_t v = 0; v < shape_.axial_s.size(); ++v) offsets_[4 * v + 3] = shape_.axial_s[v];
  offsets_on_device_ = false;
}

void GpuMedialAxis::set_shape_on_device(const TriangleMesh& topology) {
  check_shape(topology, topology.vertices);  // no offsets from the host: the sizes only
  closest_.surface().set_topology(topology);
  offsets_on_device_ = true;
}

gpu::Buffer& GpuMedialAxis::shape_positions() {
  if (closest_.surface().vertex_count() == 0) throw std::logic_error("GpuMedialAxis: set a shape first");
  return closest_.surface().vertices();
}

gpu::Buffer& GpuMedialAxis::shape_offsets() {
  return gpu::ensure_capacity(context_, offsets_buffer_, 4 * shape_.axial_s.size() * sizeof(double));
}

MedialStageResult GpuMedialAxis::run(const PointCloud& cloud, DeviceCloud* resident) {
  gpu::Batch batch(context_);
  Recorded recorded = record(batch, cloud, resident);
  if (recorded.finished) return *recorded.finished;
  const gpu::BatchTimings timings = batch.submit();
  return finish(recorded, timings);
}

GpuMedialAxis::Recorded GpuMedialAxis::record(gpu::Batch& batch, const PointCloud& cloud, DeviceCloud* resident) {
  Recorded recorded;
  recorded.start = Clock::now();
  recorded.cloud = &cloud;
  const std::size_t n = cloud.points.size();
  if (!offsets_on_device_ && offsets_.empty()) throw std::logic_error("GpuMedialAxis: set_shape first");
  if (n == 0) {
    MedialStageResult result;
    result.prune.failure = prune_failure(0, 0, prune_);
    result.prune.wall_ms = ms_since(recorded.start);
    recorded.finished = std::move(result);
    return recorded;
  }
  const detail::SliceRange range = detail::slice_range(shape_.shaft_length, medial_);
  const MedialPush push{static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(range.count),
                        static_cast<std::uint32_t>((n + 31) / 32)};
  std::vector<double> parameters(MEDIAL_PARAMETER_COUNT);
  parameters[MEDIAL_MAX_DISTANCE] = prune_.max_distance;
  parameters[MEDIAL_S0] = range.s0;
  parameters[MEDIAL_S1] = range.s1;
  parameters[MEDIAL_SLICE_LENGTH] = range.length;
  parameters[MEDIAL_PRIOR_WEIGHT] = medial_.prior_weight;
  parameters[MEDIAL_MIN_SLICE_POINTS] = static_cast<double>(medial_.min_slice_points);
  parameters[MEDIAL_MAX_SLICE_SPREAD] = medial_.max_slice_spread;
  parameters[MEDIAL_CURVE_HALF_LENGTH_MIN] = kCurveMinHalfLength;
  const std::vector<std::uint32_t> zero_counts(range.count, 0u);
  recorded.kept_bits.resize(push.word_count);
  recorded.slice_data.resize(8 * range.count);

  const auto buffer = [&](std::optional<gpu::Buffer>& b, std::size_t bytes) -> gpu::Buffer& {
    return gpu::ensure_capacity(context_, b, bytes);
  };
  const GpuSurfaceCorrespondence::Recorded closest = closest_.record(batch, cloud.points, RigidPose{}, resident);
  GpuSurface& surface = closest_.surface();
  gpu::Buffer& offsets = shape_offsets();
  gpu::Buffer& parameter_buffer = buffer(parameters_, parameters.size() * sizeof(double));
  gpu::Buffer& counts = buffer(counts_, zero_counts.size() * sizeof(std::uint32_t));
  gpu::Buffer& slices = buffer(slices_, recorded.slice_data.size() * sizeof(double));
  gpu::Buffer& kept = buffer(kept_, recorded.kept_bits.size() * sizeof(std::uint32_t));
  gpu::Buffer& curve_points = buffer(curve_points_, range.count * 4 * sizeof(float));
  gpu::Buffer& curve_count = buffer(curve_count_, sizeof(std::uint32_t));
  const std::initializer_list<std::reference_wrapper<gpu::Buffer>> bindings = {
      closest.points, surface.vertices(), surface.triangles(), offsets, closest.closest, parameter_buffer,
      buffer(samples_, 12 * n * sizeof(double)), buffer(slice_of_, n * sizeof(std::uint32_t)), counts,
      buffer(members_, n * sizeof(std::uint32_t)), buffer(residuals_, n * sizeof(double)), slices, kept,
      curve_points, curve_count};
  if (!offsets_on_device_) batch.upload<double>(offsets, offsets_);
  batch.upload<double>(parameter_buffer, parameters)
      .upload<std::uint32_t>(counts, zero_counts)
      .dispatch_1d(sample_, bindings, push, push.point_count, "medial_sample")
      .dispatch_1d(slice_, bindings, push, (push.slice_count + 1) * MEDIAL_WORKGROUP, "medial_slice")
      .download(kept, recorded.kept_bits)
      .download(slices, recorded.slice_data);
  if (curve_) {
    recorded.curve_words.resize(CURVE_RESULT_WORDS);
    batch.dispatch_1d(curve_input_, bindings, push, 1, "medial_curve_input");
    batch.download(curve_->record(batch, curve_points, curve_count, range.count), recorded.curve_words);
  }
  return recorded;
}

MedialStageResult GpuMedialAxis::finish(Recorded& recorded, const gpu::BatchTimings& timings) {
  if (recorded.finished) return *recorded.finished;
  MedialStageResult result;
  SurfacePruneResult& prune = result.prune;
  const PointCloud& cloud = *recorded.cloud;
  const std::size_t n = cloud.points.size();
  prune.gpu_ms = timings.gpu_ms_of("surface_correspondence");
  result.medial_gpu_ms = timings.gpu_ms_of("medial_");

  const std::vector<std::uint32_t>& kept_bits = recorded.kept_bits;
  for (std::size_t i = 0; i < n; ++i) {
    if (((kept_bits[i / 32] >> (i % 32)) & 1u) == 0) continue;
    prune.kept.push_back(static_cast<std::uint32_t>(i));
    prune.cloud.points.push_back(cloud.points[i]);
    if (cloud.has_pixels()) prune.cloud.pixels.push_back(cloud.pixels[i]);
  }
  prune.failure = prune_failure(n, prune.kept.size(), prune_);
  prune.ok = prune.failure.empty();
  if (prune.ok) {
    const detail::SliceRange range = detail::slice_range(shape_.shaft_length, medial_);
    std::vector<MedialSlice> fitted(range.count);
    for (std::size_t k = 0; k < range.count; ++k) {
      const double* d = &recorded.slice_data[8 * k];
      fitted[k].s = range.centre(k);
      fitted[k].point = {d[0], d[1], d[2]};
      fitted[k].count = static_cast<std::size_t>(d[3]);
      fitted[k].spread = d[4];
    }
    result.medial = keep_slices(std::move(fitted), medial_);
    if (curve_) {
      result.curve = GpuCurveRansac::choice(recorded.curve_words);
      result.curve->gpu_ms = timings.gpu_ms_of("curve_");
    }
  }
  prune.wall_ms = ms_since(recorded.start);
  return result;
}

}  // namespace sb
