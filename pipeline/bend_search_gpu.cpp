#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "compute_shaders/bend_search.h"
#include "embedded_shaders.h"
#include "geometry/rigid_fit.h"
#include "geometry/stats.h"
#include "pipeline/bend_search.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/device_layout.h"
#include "runtime/batch.h"
#include "runtime/buffer.h"

namespace sb {

namespace {

using Clock = std::chrono::steady_clock;

// A pose's POSE_DOUBLES into `out` from `first` on.
void put_pose(std::vector<double>& out, std::size_t first, const RigidPose& pose) {
  const std::vector<double> values = detail::pose_doubles(pose);
  std::copy(values.begin(), values.end(), out.begin() + static_cast<std::ptrdiff_t>(first));
}

// The candidates' scales: the shape as it is first, then the options' scales.
std::vector<double> candidate_scales(const BendSearchOptions& o) {
  std::vector<double> scales{1.0};
  scales.insert(scales.end(), o.scales.begin(), o.scales.end());
  return scales;
}

std::uint32_t groups_per_candidate(std::size_t shaft) {
  return static_cast<std::uint32_t>(std::max<std::size_t>(1, (shaft + BEND_WORKGROUP - 1) / BEND_WORKGROUP));
}

}  // namespace

struct GpuBendSearch::Buffers {
  gpu::Buffer straight, shaft;  // once per template
  std::optional<gpu::Buffer> parameters, cursors, starts, bucket_points, prepared, fits, partials;
  // run()'s own shape, pose and cloud on the device
  std::optional<GpuSurface> surface;
  std::optional<gpu::Buffer> pose, chosen;
  std::optional<DeviceCloud> cloud;
  Buffers(gpu::Context& context, const StickTemplate& stick)
      : straight(context, std::max<std::size_t>(1, stick.surface.vertices.size()) * 4 * sizeof(double)),
        shaft(context, std::max<std::size_t>(1, stick.labels.shaft_vertices.size()) * sizeof(std::uint32_t)) {}
};

GpuBendSearch::GpuBendSearch(gpu::Context& context, const StickTemplate& stick, BendSearchOptions options)
    : context_(context),
      stick_(stick),
      options_(std::move(options)),
      grid_(context, {shaders::bend_grid(), 5, sizeof(BendSearchPush), BEND_WORKGROUP}),
      search_(context, {shaders::bend_search(), 14, sizeof(BendSearchPush), BEND_WORKGROUP}),
      fit_(context, {shaders::bend_search_fit(), 4, sizeof(BendSearchPush), BEND_WORKGROUP}),
      shape_kernel_(context, {shaders::bend_shape(), BEND_SHAPE_BINDING_COUNT, sizeof(BendSearchPush), BEND_WORKGROUP}),
      buffers_(std::make_unique<Buffers>(context, stick)) {
  if (options_.scales.size() + 1 > BEND_MAX_CANDIDATES)
    throw std::invalid_argument("bend search on the GPU: at most " + std::to_string(BEND_MAX_CANDIDATES - 1) + " scales");
  if (options_.reaches.size() > BEND_MAX_ROUNDS)
    throw std::invalid_argument("bend search on the GPU: at most " + std::to_string(BEND_MAX_ROUNDS) + " reaches");
  for (std::size_t k = 1; k < options_.reaches.size(); ++k)
    if (!(options_.reaches[k] > 0) || options_.reaches[k] > options_.reaches[0])
      throw std::invalid_argument("bend search on the GPU: the reaches must be positive and none above the first");
  if (!stick.surface.vertices.empty()) buffers_->straight.upload<double>(detail::to_dvec4s(stick.surface.vertices));
  std::vector<std::uint32_t> shaft;
  for (const std::int32_t v : stick.labels.shaft_vertices) shaft.push_back(static_cast<std::uint32_t>(v));
  if (!shaft.empty()) buffers_->shaft.upload<std::uint32_t>(shaft);
}

GpuBendSearch::~GpuBendSearch() = default;

void GpuBendSearch::follow(const std::vector<Vec3>& shape, DeviceCloud& cloud) {
  shape_ = &shape;
  cloud_ = &cloud;
  shape_on_device_ = nullptr;
  pose_on_device_ = nullptr;
  recorded_ = done_ = false;
}

void GpuBendSearch::record_after_icp(gpu::Batch& batch, GpuSurface& shape_on_device, gpu::Buffer& pose,
                                     std::uint32_t pose_offset) {
  const auto start = Clock::now();
  if (!shape_ || !cloud_) throw std::logic_error("GpuBendSearch: follow() a frame first");
  recorded_ = false;
  shape_on_device_ = &shape_on_device;
  pose_on_device_ = &pose;
  pose_offset_ = pose_offset;
  const std::vector<Vec3>& shape = *shape_;
  const std::size_t shaft_count = stick_.labels.shaft_vertices.size();
  if (options_.scales.empty() || options_.reaches.empty() || shape.size() != stick_.surface.vertices.size() ||
      shape_on_device.vertex_count() != shape.size() || shaft_count == 0)
    return;  // result(): the shape as it is, as search_bend gives it
  Buffers& b = *buffers_;
  const std::vector<double> scales = candidate_scales(options_);
  const auto candidates = static_cast<std::uint32_t>(scales.size());
  const std::uint32_t groups = groups_per_candidate(shaft_count);
  const std::size_t points = cloud_->size();

  // The straight template onto the shape as search_bend poses it onto the posed shape (the
  // pose applied after: the fit moves with it).
  straight_pose_ = straight_pose_of(stick_, shape);
  Vec3 centre = Vec3::Zero();
  for (const std::int32_t v : stick_.labels.shaft_vertices) centre += shape[static_cast<std::size_t>(v)];
  centre /= static_cast<double>(shaft_count);
  std::vector<double> parameters(BEND_PARAMETER_DOUBLES, 0.0);
  parameters[BEND_PARAMETER_CELL] = options_.reaches.front();
  put_pose(parameters, BEND_PARAMETER_STRAIGHT_POSE, straight_pose_);
  for (int k = 0; k < 3; ++k) parameters[BEND_PARAMETER_CENTRE + static_cast<std::size_t>(k)] = centre[k];
  const Vec3 shaft_direction = straight_pose_.rotation * stick_.labels.axis_direction.normalized();
  for (int k = 0; k < 3; ++k) parameters[BEND_PARAMETER_SHAFT_DIRECTION + static_cast<std::size_t>(k)] = shaft_direction[k];
  std::copy(options_.reaches.begin(), options_.reaches.end(), parameters.begin() + BEND_PARAMETER_REACHES);
  fits_.assign(std::size_t{candidates} * BEND_FIT_DOUBLES, 0.0);
  for (std::uint32_t k = 0; k < candidates; ++k) {
    fits_[k * BEND_FIT_DOUBLES + BEND_FIT_SCALE] = scales[k];
    put_pose(fits_, k * BEND_FIT_DOUBLES + BEND_FIT_POSE, RigidPose{});
  }

  gpu::Buffer& parameter_buffer = gpu::ensure_capacity(context_, b.parameters, parameters.size() * sizeof(double));
  gpu::Buffer& cursors = gpu::ensure_capacity(context_, b.cursors, BEND_GRID_CELLS * sizeof(std::uint32_t));
  gpu::Buffer& starts = gpu::ensure_capacity(context_, b.starts, (BEND_GRID_CELLS + 1) * sizeof(std::uint32_t));
  gpu::Buffer& bucket_points =
      gpu::ensure_capacity(context_, b.bucket_points, std::max<std::size_t>(1, points) * sizeof(std::uint32_t));
  gpu::Buffer& prepared = gpu::ensure_capacity(context_, b.prepared, 2 * shaft_count * 4 * sizeof(double));
  gpu::Buffer& fits = gpu::ensure_capacity(context_, b.fits, fits_.size() * sizeof(double));
  gpu::Buffer& partials =
      gpu::ensure_capacity(context_, b.partials, std::size_t{candidates} * groups * BEND_TERMS * sizeof(double));
  cloud_->upload(batch);
  shape_on_device.upload_positions(batch);
  batch.upload<double>(parameter_buffer, parameters).upload<double>(fits, fits_);

  BendSearchPush push{};
  push.point_count = static_cast<std::uint32_t>(points);
  push.vertex_count = static_cast<std::uint32_t>(shape.size());
  push.shaft_count = static_cast<std::uint32_t>(shaft_count);
  push.candidate_count = candidates;
  push.groups_per_candidate = groups;
  push.pose_offset = pose_offset;
  const auto points_items = static_cast<std::uint32_t>(std::max<std::size_t>(1, points));
  gpu::Buffer& cloud = cloud_->buffer();
  const auto grid_step = [&](std::uint32_t mode, std::uint32_t items, const char* label) {
    push.mode = mode;
    batch.dispatch_1d(grid_, {cloud, parameter_buffer, cursors, starts, bucket_points}, push, items, label);
  };
  grid_step(BEND_GRID_MODE_CLEAR, BEND_GRID_CELLS, "bend_grid");
  grid_step(BEND_GRID_MODE_COUNT, points_items, "bend_grid");
  grid_step(BEND_GRID_MODE_SCAN, BEND_WORKGROUP, "bend_grid");
  grid_step(BEND_GRID_MODE_FILL, points_items, "bend_grid");
  const auto search_step = [&](std::uint32_t mode, std::uint32_t items, const char* label) {
    push.mode = mode;
    batch.dispatch_1d(search_,
                      {cloud, parameter_buffer, starts, bucket_points, shape_on_device.vertices(),
                       shape_on_device.triangles(), shape_on_device.ring_offsets(), shape_on_device.ring_triangles(),
                       b.straight, b.shaft, pose, prepared, fits, partials},
                      push, items, label);
  };
  search_step(BEND_MODE_PREPARE, push.shaft_count, "bend_prepare");
  const std::uint32_t pair_items = candidates * groups * BEND_WORKGROUP;
  for (std::uint32_t round = 0; round <= options_.reaches.size(); ++round) {
    const bool score = round == options_.reaches.size();
    push.round = score ? round - 1 : round;  // the score at the last reach
    search_step(score ? BEND_MODE_SCORE : BEND_MODE_PAIRS, pair_items, score ? "bend_score" : "bend_pairs");
    push.mode = score ? BEND_MODE_SCORE : BEND_MODE_PAIRS;
    batch.dispatch_1d(fit_, {parameter_buffer, partials, fits, pose}, push, candidates * BEND_WORKGROUP, "bend_fit");
  }
  batch.download(fits, fits_);
  recorded_ = true;
  host_ms_ = ms_since(start);
}

void GpuBendSearch::ran(const gpu::BatchTimings& timings) {
  done_ = true;
  gpu_ms_.reset();
  if (recorded_) gpu_ms_ = timings.gpu_ms_of("bend_");
}

BendSearchResult GpuBendSearch::result(const RigidPose& pose) {
  const auto start = Clock::now();
  if (!shape_ || !done_) throw std::logic_error("GpuBendSearch: result() before its submission ran");
  const std::vector<Vec3>& shape = *shape_;
  BendSearchResult out;
  out.shape.reserve(shape.size());
  for (const Vec3& x : shape) out.shape.push_back(pose.apply(x));
  const std::vector<double> scales = candidate_scales(options_);
  if (recorded_) {
    const auto fit_value = [&](std::size_t k, std::uint32_t field) { return fits_[k * BEND_FIT_DOUBLES + field]; };
    out.seen_vertices = static_cast<std::size_t>(fit_value(0, BEND_FIT_FACING));
    out.covered = static_cast<std::size_t>(fit_value(0, BEND_FIT_COVERED));
    out.score = fit_value(0, BEND_FIT_SCORE);
    out.candidate_scores.push_back(out.score);
    std::size_t best = 0;
    for (std::size_t k = 0; k < scales.size(); ++k) out.unsolved_rounds += static_cast<std::size_t>(fit_value(k, BEND_FIT_UNSOLVED));
    for (std::size_t k = 1; k < scales.size(); ++k) {
      out.candidate_scores.push_back(scales[k] == 1 ? 0.0 : fit_value(k, BEND_FIT_SCORE));
      if (scales[k] == 1 || fit_value(k, BEND_FIT_SCORE) <= out.score) continue;  // on a tie the shape as it is
      best = k;
      out.scale = scales[k];
      out.covered = static_cast<std::size_t>(fit_value(k, BEND_FIT_COVERED));
      out.score = fit_value(k, BEND_FIT_SCORE);
    }
    if (best != 0) {
      const RigidPose straight = pose * straight_pose_;
      const RigidPose moved = detail::pose_from_doubles(fits_, best * BEND_FIT_DOUBLES + BEND_FIT_POSE);
      for (std::size_t i = 0; i < shape.size(); ++i) {
        const Vec3 unbent = straight.apply(stick_.surface.vertices[i]);
        out.shape[i] = moved.apply(unbent + out.scale * (out.shape[i] - unbent));
      }
    }
  }
  out.gpu_ms = gpu_ms_;
  out.wall_ms = host_ms_ + ms_since(start);
  return out;
}

void GpuBendSearch::record_shape(gpu::Batch& batch, gpu::Buffer& chosen) {
  if (!shape_on_device_ || !pose_on_device_) throw std::logic_error("GpuBendSearch: record_shape() before record_after_icp()");
  const std::size_t n = shape_on_device_->vertex_count();
  if (chosen.size_bytes() < 4 * n * sizeof(double)) throw std::logic_error("GpuBendSearch: the chosen shape's buffer is too small");
  Buffers& b = *buffers_;
  BendSearchPush push{};
  push.vertex_count = static_cast<std::uint32_t>(n);
  push.candidate_count = recorded_ ? static_cast<std::uint32_t>(candidate_scales(options_).size()) : 0u;
  push.pose_offset = pose_offset_;
  gpu::Buffer& parameters = gpu::ensure_capacity(context_, b.parameters, BEND_PARAMETER_DOUBLES * sizeof(double));
  gpu::Buffer& fits = gpu::ensure_capacity(context_, b.fits, BEND_FIT_DOUBLES * sizeof(double));
  batch.dispatch_1d(shape_kernel_, {shape_on_device_->vertices(), b.straight, parameters, *pose_on_device_, fits, chosen},
                    push, push.vertex_count, "bend_shape");
}

BendSearchResult GpuBendSearch::run(const std::vector<Vec3>& shape, const RigidPose& pose, const std::vector<Vec3>& cloud) {
  const auto start = Clock::now();
  Buffers& b = *buffers_;
  if (!b.surface) b.surface.emplace(context_);
  if (!b.cloud) b.cloud.emplace(context_);
  b.cloud->set(cloud);
  follow(shape, *b.cloud);
  gpu::Batch batch(context_);
  if (shape.size() == stick_.surface.vertices.size()) {
    b.surface->set({shape, stick_.surface.triangles});
    const std::vector<double> pose_values = detail::pose_doubles(pose);
    gpu::Buffer& pose_buffer = gpu::ensure_capacity(context_, b.pose, pose_values.size() * sizeof(double));
    batch.upload<double>(pose_buffer, pose_values);
    record_after_icp(batch, *b.surface, pose_buffer, 0);
  }
  std::vector<double> chosen(4 * shape.size());
  if (shape_on_device_ == &*b.surface && !shape.empty()) {
    gpu::Buffer& chosen_buffer = gpu::ensure_capacity(context_, b.chosen, chosen.size() * sizeof(double));
    record_shape(batch, chosen_buffer);
    batch.download(chosen_buffer, chosen);
  }
  ran(batch.submit());
  device_shape_ = detail::from_dvec4s(chosen);
  BendSearchResult out = result(pose);
  out.wall_ms = ms_since(start);
  return out;
}

}  // namespace sb
