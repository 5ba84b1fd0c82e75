// The only file that includes Open3D besides reconstruction/global_alignment.cpp (the library's
// use): its ICP is a peer measured here, nowhere else.
#include "benchmarks/peers.h"

#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "benchmarks/stats.h"
#include "geometry/stats.h"
#include "reconstruction/sgm.h"
#include "fem_gpu/bend_solver.h"
#include "fem_gpu/corotational_gpu.h"
#include "fem_gpu/synthetic_frames.h"
#include "runtime/context.h"

namespace sb::bench {

using nlohmann::json;

namespace {

// Inlier RMSE of `cloud` against `surface` at `pose` (template -> camera), point to surface, by
// the CPU reference: the one measure both ICPs are judged by (Open3D's own inlier_rmse is to
// the nearest target point, not the surface).
struct FitQuality {
  double fitness = 0, rmse_mm = 0;
};
FitQuality fit_quality(const TriangleMesh& surface, const std::vector<Vec3>& cloud, const RigidPose& pose,
                       double max_distance) {
  CpuSurfaceCorrespondence closest;
  closest.set_surface(surface);
  const CorrespondenceResult c = closest.run(cloud, pose);
  double sum = 0;
  std::size_t inliers = 0;
  for (const SurfacePoint& p : c.closest)
    if (p.triangle >= 0 && p.distance <= max_distance) {
      sum += p.distance * p.distance;
      ++inliers;
    }
  FitQuality q;
  if (!cloud.empty()) q.fitness = static_cast<double>(inliers) / static_cast<double>(cloud.size());
  if (inliers) q.rmse_mm = 1000 * std::sqrt(sum / static_cast<double>(inliers));
  return q;
}

// How far `pose` is from the identity: the move of `centre` (mm) and the turn (degrees).
json pose_error_json(const RigidPose& pose, const Vec3& centre) {
  const double angle = std::acos(std::clamp((pose.rotation.trace() - 1) / 2, -1.0, 1.0));
  return {{"translation_mm", 1000 * (pose.apply(centre) - centre).norm()},
          {"rotation_deg", angle * 180 / std::numbers::pi}};
}

Vec3 centroid(const std::vector<Vec3>& points) {
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : points) centre += p;
  return points.empty() ? centre : Vec3(centre / static_cast<double>(points.size()));
}

}  // namespace

RigidPose offset_pose(const std::vector<Vec3>& cloud) {
  const Vec3 centre = centroid(cloud);
  RigidPose pose;
  pose.rotation = Eigen::AngleAxisd(2 * std::numbers::pi / 180, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  pose.translation = centre - pose.rotation * centre + Vec3(0.003, -0.004, 0.0);
  return pose;
}

json icp_peer(const BackendRun& cpu, const StickTemplate& stick, gpu::Context* context, int repeats) {
  const TriangleMesh surface{cpu.last.positions, stick.surface.triangles};
  const std::vector<Vec3>& cloud = cpu.last.cloud.points;
  const IcpOptions options = PipelineOptions{}.icp;
  const RigidPose start = offset_pose(cloud);
  json j = {{"points", cloud.size()},
            {"surface_vertices", surface.vertices.size()},
            {"start_offset", pose_error_json(start, centroid(cloud))},
            {"max_distance_m", options.max_distance},
            {"max_iterations", options.max_iterations},
            {"rmse_measure", "point to surface, inliers within max_distance_m (CPU reference)"}};
  const auto ours = [&](IcpStage& icp, const char* name) {
    icp.set_surface(surface);
    IcpResult r;
    const double ms = timed_median(repeats, [&] { r = icp.run(cloud, start); });
    const FitQuality q = fit_quality(surface, cloud, r.pose, options.max_distance);
    j[name] = {{"ms", ms},           {"iterations", r.iterations}, {"fitness", q.fitness}, {"rmse_mm", q.rmse_mm},
               {"ok", r.ok},         {"pose_error_to_fitted", pose_error_json(r.pose, centroid(cloud))}};
    if (r.gpu_ms) j[name]["gpu_ms"] = *r.gpu_ms;
  };
  CpuIcp cpu_icp(options);
  ours(cpu_icp, "ours_cpu");
  if (context) {
    GpuIcp gpu_icp(*context, options);
    ours(gpu_icp, "ours_gpu");
  }

  namespace reg = open3d::pipelines::registration;
  open3d::geometry::TriangleMesh mesh;
  mesh.vertices_ = surface.vertices;
  for (const Triangle& t : surface.triangles) mesh.triangles_.emplace_back(t[0], t[1], t[2]);
  mesh.ComputeVertexNormals();
  open3d::geometry::PointCloud target;  // the template's vertices with their normals
  target.points_ = mesh.vertices_;
  target.normals_ = mesh.vertex_normals_;
  open3d::geometry::PointCloud source;
  source.points_ = cloud;
  // Open3D moves the source (the cloud) onto the target: camera -> template, our pose inverted.
  reg::RegistrationResult r;
  const double ms = timed_median(repeats, [&] {
    r = reg::RegistrationICP(source, target, options.max_distance, start.inverse().matrix(),
                             reg::TransformationEstimationPointToPlane(),
                             reg::ICPConvergenceCriteria(1e-6, 1e-6, options.max_iterations));
  });
  const RigidPose pose = RigidPose::from_matrix(r.transformation_).inverse();
  const FitQuality q = fit_quality(surface, cloud, pose, options.max_distance);
  j["open3d"] = {{"ms", ms},
                 {"fitness", q.fitness},
                 {"rmse_mm", q.rmse_mm},
                 {"open3d_inlier_rmse_mm", 1000 * r.inlier_rmse_},
                 {"pose_error_to_fitted", pose_error_json(pose, centroid(cloud))}};
  return j;
}

json stereo_peer(const BackendRun& cpu, const LoadedFrames& frames, gpu::Context* context, int repeats) {
  const auto k = static_cast<std::size_t>(cpu.last_frame);
  const cv::Mat &left = frames.left[k], &right = frames.right[k];
  const StereoCalibration& calibration = frames.shot.calibration;
  const StereoRectification rectification = make_rectification(calibration);
  StereoRegion region;
  region.rect = cpu.last.stereo_rect;
  region.min_disparity = cpu.last.stereo_min_disparity;
  region.num_disparities = cpu.last.stereo_disparities;
  const StereoOptions options = PipelineOptions{}.stereo;
  int full_min = 0, full_count = 0;
  disparity_window(rectification, options, full_min, full_count);
  json j = {{"frame", cpu.last_frame},
            {"width", left.cols},
            {"height", left.rows},
            {"full_disparities", full_count},
            {"region", {{"x", region.rect.x}, {"y", region.rect.y}, {"width", region.rect.width},
                        {"height", region.rect.height}, {"min_disparity", region.min_disparity},
                        {"disparities", region.num_disparities}}}};
  const auto time = [&](StereoStage& stage, const StereoRegion& where, const char* key) {
    StereoResult r;
    const double ms = timed_median(repeats, [&] { r = stage.run(left, right, where); });
    json entry = {{"ms", ms}, {"points", r.cloud.size()}, {"ok", r.ok}};
    if (r.gpu_ms) entry["gpu_ms"] = *r.gpu_ms;
    j[key] = entry;
  };
  SgbmStereo sgbm(rectification, calibration, options);
  time(sgbm, StereoRegion{}, "sgbm_full");
  time(sgbm, region, "sgbm_region");
  CpuSgmStereo cpu_sgm(rectification, calibration, options);
  time(cpu_sgm, region, "sgm_cpu_region");
  if (context) {
    GpuSgmStereo gpu_sgm(*context, rectification, calibration, options);
    time(gpu_sgm, region, "sgm_gpu_region");
    time(gpu_sgm, StereoRegion{}, "sgm_gpu_full");
  }
  return j;
}

json flow_peer(const LoadedFrames& frames, gpu::Context* context, int repeats) {
  const cv::Mat& previous = frames.left[frames.left.size() - 2];
  const cv::Mat& current = frames.left.back();
  json j = {{"width", current.cols}, {"height", current.rows}};
  CpuMotionMask cpu_mask;
  MotionMaskResult m;
  j["motion_mask_cpu_ms"] = timed_median(repeats, [&] { m = cpu_mask.run(previous, current); });
  if (context) {
    GpuMotionMask gpu_mask(*context);
    j["motion_mask_gpu_ms"] = timed_median(repeats, [&] { m = gpu_mask.run(previous, current); });
    if (m.gpu_ms) j["motion_mask_gpu_timestamp_ms"] = *m.gpu_ms;
  }
  const cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
  cv::Mat flow;
  j["opencv_dis_fast_ms"] = timed_median(repeats, [&] { dis->calc(previous, current, flow); });
  return j;
}

json fem_peer(const StickTemplate& stick, gpu::Context* context, int gpu_iterations) {
  const double angle = 8.0 * std::numbers::pi / 180;  // A-C, about the slap shot's peak
  const PipelineOptions defaults;
  const auto constraints = fem::synthetic_stick_frame(stick, angle, defaults.weights);
  fem::CpuBendSolver cpu(stick.volume, defaults.material, defaults.fem);
  const fem::SolveResult c = cpu.solve(constraints);
  json j = {{"bend_ac_deg", 8.0},
            {"vertices", stick.volume.vertices.size()},
            {"tets", stick.volume.tets.size()},
            {"cpu_ldlt", {{"ms", c.milliseconds}, {"outer_iterations", c.outer_iterations}, {"converged", c.converged}}}};
  if (!context) return j;
  fem::GpuSolveOptions options;
  options.max_iterations = gpu_iterations;
  fem::GpuCorotationalSolver gpu(*context, stick.volume, defaults.material, options);
  const fem::SolveResult g = gpu.solve(constraints);
  const double d = largest_distance(g.positions, c.positions);
  j["gpu"] = {{"solver", gpu.name()},
              {"ms", g.milliseconds},
              {"gpu_ms", g.gpu_milliseconds.value_or(0.0)},
              {"linear_iterations", g.linear_iterations},
              {"iteration_cap", gpu_iterations},
              {"relative_residual", g.relative_residual},
              {"converged", g.converged},
              {"max_difference_from_cpu_mm", 1000 * d}};
  return j;
}

}  // namespace sb::bench
