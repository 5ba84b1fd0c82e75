#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "compute_shaders/sgm.h"
#include "embedded_shaders.h"
#include "geometry/stats.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/internal.h"
#include "reconstruction/sgm.h"
#include "runtime/batch.h"
#include "runtime/context.h"

namespace sb {

namespace {

// Both maps of a camera interleaved (x, y) per pixel, as the shader's vec2.
void append_map(std::vector<float>& out, const cv::Mat& map_x, const cv::Mat& map_y) {
  for (int v = 0; v < map_x.rows; ++v)
    for (int u = 0; u < map_x.cols; ++u) {
      out.push_back(map_x.at<float>(v, u));
      out.push_back(map_y.at<float>(v, u));
    }
}

std::vector<float> maps_of(const StereoRectification& r) {
  std::vector<float> maps;
  maps.reserve(4 * r.map0x.total());
  append_map(maps, r.map0x, r.map0y);
  append_map(maps, r.map1x, r.map1y);
  return maps;
}

std::vector<float> camera_of(const StereoRectification& r, const StereoOptions& o) {
  const cv::Mat& q = r.Q;
  // stereoRectify's Q: only these entries vary; reprojection in the shader assumes the rest.
  if (q.at<double>(0, 0) != 1 || q.at<double>(1, 1) != 1 || q.at<double>(0, 1) != 0 || q.at<double>(0, 2) != 0 ||
      q.at<double>(1, 0) != 0 || q.at<double>(1, 2) != 0 || q.at<double>(2, 0) != 0 || q.at<double>(2, 1) != 0 ||
      q.at<double>(2, 2) != 0 || q.at<double>(3, 0) != 0 || q.at<double>(3, 1) != 0)
    throw std::invalid_argument("gpu sgm: the rectification's Q is not of stereoRectify's form");
  std::vector<float> c(SGM_CAMERA_FLOATS, 0.0f);
  c[SGM_CAMERA_Q03] = static_cast<float>(q.at<double>(0, 3));
  c[SGM_CAMERA_Q13] = static_cast<float>(q.at<double>(1, 3));
  c[SGM_CAMERA_Q23] = static_cast<float>(q.at<double>(2, 3));
  c[SGM_CAMERA_Q32] = static_cast<float>(q.at<double>(3, 2));
  c[SGM_CAMERA_Q33] = static_cast<float>(q.at<double>(3, 3));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[SGM_CAMERA_ROTATION + static_cast<std::size_t>(3 * i + j)] = static_cast<float>(r.R0.at<double>(j, i));
  c[SGM_CAMERA_MIN_DEPTH] = static_cast<float>(o.min_depth_m);
  c[SGM_CAMERA_MAX_DEPTH] = o.clip_to_depth_range ? static_cast<float>(o.max_depth_m) : 0.0f;
  return c;
}

void append_bytes(std::vector<std::uint32_t>& words, const cv::Mat& image) {
  const cv::Mat mono = to_mono(image);
  const cv::Mat continuous = mono.isContinuous() ? mono : mono.clone();
  const std::size_t first = words.size();
  words.resize(first + (continuous.total() + 3) / 4, 0u);
  std::memcpy(words.data() + first, continuous.data, continuous.total());  // little-endian: byte k is pixel 4w+k
}

std::uint32_t aggregate_workgroup(const gpu::Context& context) {
  return std::clamp(context.device().subgroup_size, SGM_AGGREGATE_MIN_WORKGROUP, SGM_AGGREGATE_MAX_WORKGROUP);
}

}  // namespace

GpuSgmStereo::GpuSgmStereo(gpu::Context& context, const StereoRectification& rectification,
                           const StereoCalibration& calibration, StereoOptions options, SgmOptions sgm,
                           bool read_back_disparity)
    : context_(context),
      rectification_(rectification),
      calibration_(calibration),
      options_(options),
      sgm_(sgm),
      read_back_disparity_(read_back_disparity),
      image_(context, {shaders::sgm_image(), 4, sizeof(SgmPush), 64}),
      aggregate_(context, {shaders::sgm_aggregate(), 2, sizeof(SgmPush), aggregate_workgroup(context)}),
      disparity_(context, {shaders::sgm_disparity(), 5, sizeof(SgmPush), 64}),
      cloud_(context, {shaders::sgm_cloud(), 8, sizeof(SgmPush), 64}),
      maps_(context, 4 * rectification.map0x.total() * sizeof(float)),
      camera_(context, SGM_CAMERA_FLOATS * sizeof(float)) {
  check_sgm_options(sgm);
  check_sgm_window(rectification, options);
  maps_.upload<float>(maps_of(rectification));
  camera_.upload<float>(camera_of(rectification, options));
}

GpuSgmStereo::~GpuSgmStereo() = default;

StereoResult GpuSgmStereo::run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region) {
  return match(left, right, region, nullptr, nullptr);
}

StereoResult GpuSgmStereo::run_moving(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region,
                                      gpu::Buffer& motion_mask, DeviceCloud& resident) {
  if (motion_mask.size_bytes() < (left.total() + 3) / 4 * sizeof(std::uint32_t))
    throw std::invalid_argument("gpu sgm: the motion mask is smaller than the image");
  if (!resident_) {
    detail::require_float64(context_, "the resident cloud");
    resident_.emplace(context_, gpu::PipelineDesc{shaders::sgm_resident(), 3, sizeof(SgmPush), 64});
  }
  return match(left, right, region, &motion_mask, &resident);
}

StereoResult GpuSgmStereo::match(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region,
                                 gpu::Buffer* motion_mask, DeviceCloud* resident) {
  const auto start = std::chrono::steady_clock::now();
  StereoResult result;
  if (const std::string problem = stereo_input_problem(calibration_, left, right); !problem.empty()) {
    result.failure = problem;
    return result;
  }
  const cv::Size size(calibration_.image_width, calibration_.image_height);
  const StereoRegion resolved = resolve_region(region, rectification_, options_, size);
  const SgmGeometry g = SgmGeometry::of(resolved, size);
  result.rect = resolved.rect;
  result.min_disparity = g.dmin;
  result.num_disparities = g.disparities;
  const auto W = static_cast<std::uint32_t>(g.width), H = static_cast<std::uint32_t>(g.height);
  const auto rw = static_cast<std::uint32_t>(g.rw), rh = static_cast<std::uint32_t>(g.rh);
  const std::size_t region_pixels = std::size_t{rw} * rh, pixels = std::size_t{W} * H;
  if (region_pixels == 0) {
    result.failure = "stereo: the region to match is empty";
    return result;
  }

  std::vector<std::uint32_t> raw;
  raw.reserve(2 * ((pixels + 3) / 4));
  append_bytes(raw, left);
  append_bytes(raw, right);
  const std::uint32_t pairs = (static_cast<std::uint32_t>(g.disparities) + 1) / 2;
  gpu::Buffer& raw_buffer = gpu::ensure_capacity(context_, raw_, raw.size() * sizeof(std::uint32_t));
  gpu::Buffer& rectified = gpu::ensure_capacity(context_, rectified_, 2 * pixels * sizeof(std::uint32_t));
  gpu::Buffer& census = gpu::ensure_capacity(context_, census_, 2 * pixels * sizeof(std::uint32_t));
  gpu::Buffer& sums = gpu::ensure_capacity(context_, sums_, region_pixels * pairs * sizeof(std::uint32_t));
  gpu::Buffer& left_best = gpu::ensure_capacity(context_, left_best_, region_pixels * sizeof(std::int32_t));
  gpu::Buffer& subpixel = gpu::ensure_capacity(context_, subpixel_, region_pixels * sizeof(float));
  gpu::Buffer& right_best = gpu::ensure_capacity(
      context_, right_best_, std::max<std::size_t>(1, std::size_t(g.right_w) * rh) * sizeof(std::int32_t));
  gpu::Buffer& disparity = gpu::ensure_capacity(context_, disparity_map_, region_pixels * sizeof(float));
  gpu::Buffer& dense = gpu::ensure_capacity(context_, dense_, region_pixels * 4 * sizeof(float));
  gpu::Buffer& slots = gpu::ensure_capacity(context_, slots_, region_pixels * sizeof(std::uint32_t));
  gpu::Buffer& rows = gpu::ensure_capacity(context_, rows_, SGM_ROWS_WORDS(std::size_t{rh}) * sizeof(std::uint32_t));
  gpu::Buffer& points = gpu::ensure_capacity(context_, points_, region_pixels * 4 * sizeof(std::uint32_t));

  SgmPush push{};
  push.width = W;
  push.height = H;
  push.x0 = static_cast<std::uint32_t>(g.x0);
  push.y0 = static_cast<std::uint32_t>(g.y0);
  push.rw = rw;
  push.rh = rh;
  push.dmin = g.dmin;
  push.disparities = static_cast<std::uint32_t>(g.disparities);
  push.pairs = pairs;
  push.right_x0 = g.right_x0;
  push.right_w = static_cast<std::uint32_t>(g.right_w);
  push.p1 = sgm_.p1;
  push.p2 = sgm_.p2;
  push.uniqueness = sgm_.uniqueness_percent;
  push.lr_max_diff = sgm_.lr_max_diff;
  push.median = sgm_.median ? 1u : 0u;
  push.gate = motion_mask ? 1u : 0u;

  gpu::Batch batch(context_);
  batch.upload<std::uint32_t>(raw_buffer, raw);
  const auto run_mode = [&](const gpu::ComputePipeline& pipeline,
                            std::initializer_list<std::reference_wrapper<gpu::Buffer>> buffers, std::uint32_t mode,
                            std::size_t items, const char* label) {
    if (items == 0) return;
    push.mode = mode;
    push.item_count = static_cast<std::uint32_t>(items);
    batch.dispatch_1d(pipeline, buffers, push, push.item_count, label);
  };
  run_mode(image_, {raw_buffer, maps_, rectified, census}, SGM_MODE_RECTIFY, 2 * pixels, "sgm_rectify");
  run_mode(image_, {raw_buffer, maps_, rectified, census}, SGM_MODE_CENSUS, 2 * std::size_t{W} * rh, "sgm_census");
  for (std::uint32_t path = SGM_PATH_LEFT_TO_RIGHT; path < sgm_.paths; ++path) {
    push.path = path;
    const auto lines = static_cast<std::size_t>(SgmPathLines::of(path, g.rw, g.rh).count);
    run_mode(aggregate_, {census, sums}, 0, lines * aggregate_.workgroup_size(), "sgm_path");
  }
  run_mode(disparity_, {sums, left_best, subpixel, right_best, disparity}, SGM_MODE_SELECT_LEFT, region_pixels,
           "sgm_select_left");
  run_mode(disparity_, {sums, left_best, subpixel, right_best, disparity}, SGM_MODE_SELECT_RIGHT,
           std::size_t(g.right_w) * rh, "sgm_select_right");
  run_mode(disparity_, {sums, left_best, subpixel, right_best, disparity}, SGM_MODE_FILTER, region_pixels,
           "sgm_filter");
  // Ungated, the mask's binding is never read: any buffer serves.
  gpu::Buffer& mask = motion_mask ? *motion_mask : rows;
  const std::initializer_list<std::reference_wrapper<gpu::Buffer>> cloud_buffers = {
      disparity, maps_, camera_, dense, slots, rows, points, mask};
  run_mode(cloud_, cloud_buffers, SGM_MODE_POINTS, region_pixels, "sgm_points");
  run_mode(cloud_, cloud_buffers, SGM_MODE_ROWS, rh, "sgm_rows");
  run_mode(cloud_, cloud_buffers, SGM_MODE_OFFSETS, 1, "sgm_offsets");
  run_mode(cloud_, cloud_buffers, SGM_MODE_WRITE, region_pixels, "sgm_write");
  if (resident)
    run_mode(*resident_, {rows, points, resident->reserve(region_pixels)}, 0, region_pixels, "sgm_resident");
  std::vector<std::uint32_t> total(1, 0u), valid(1, 0u);
  batch.download(rows, total, SGM_ROWS_TOTAL(std::size_t{rh})).download(rows, valid, SGM_ROWS_VALID_TOTAL(std::size_t{rh}));
  std::vector<float> region_disparity;
  if (read_back_disparity_) {
    region_disparity.resize(region_pixels);
    batch.download(disparity, region_disparity);
  }
  const gpu::BatchTimings timings = batch.submit();
  result.match_ms = timings.wall_ms;

  const auto read_start = std::chrono::steady_clock::now();
  const std::vector<std::uint32_t> cloud = total[0] > 0 ? points.download<std::uint32_t>(4 * std::size_t{total[0]})
                                                        : std::vector<std::uint32_t>{};
  result.cloud.points.reserve(total[0]);
  result.cloud.pixels.reserve(total[0]);
  for (std::size_t i = 0; i < total[0]; ++i) {
    float xyz[3];
    std::memcpy(xyz, &cloud[4 * i], sizeof(xyz));
    result.cloud.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    const std::uint32_t pixel = cloud[4 * i + 3];
    result.cloud.pixels.push_back({static_cast<int>(pixel & 0xffffu), static_cast<int>(pixel >> 16)});
  }
  if (read_back_disparity_) {
    result.disparity = cv::Mat(size, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    for (std::uint32_t y = 0; y < rh; ++y)
      std::memcpy(result.disparity.ptr<float>(g.y0 + static_cast<int>(y)) + g.x0, &region_disparity[std::size_t{y} * rw],
                  rw * sizeof(float));
  }
  result.gated_points = valid[0] - total[0];
  if (resident) resident->written(total[0]);
  result.reproject_ms = ms_since(read_start);
  result.ok = !result.cloud.points.empty();
  if (!result.ok) result.failure = "stereo: no valid disparity in the depth range";
  result.wall_ms = ms_since(start);
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  return result;
}

}  // namespace sb
