// The only file of the library that includes Open3D.
#include "reconstruction/global_alignment.h"

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/utility/Random.h>

#include <Eigen/Geometry>

#include "reconstruction/internal.h"

namespace sb {

namespace reg = open3d::pipelines::registration;
using detail::Clock;
using detail::ms_since;

RigidPose flipped_about_axis(const RigidPose& pose, const ShaftAxis& axis) {
  RigidPose turn;
  turn.rotation = Eigen::AngleAxisd(M_PI, axis.direction.normalized()).toRotationMatrix();
  turn.translation = axis.origin - turn.rotation * axis.origin;
  return pose * turn;
}

GlobalAlignmentResult align_global(const TriangleMesh& template_surface, const ShaftAxis& axis, const PointCloud& cloud,
                                   const GlobalAlignmentOptions& o) {
  const auto start = Clock::now();
  GlobalAlignmentResult result;
  const auto fail = [&](std::string why) {
    result.ok = false;
    result.failure = "global alignment: " + std::move(why);
    result.wall_ms = ms_since(start);
    return result;
  };
  std::vector<Eigen::Vector3d> finite;
  for (const Vec3& p : cloud.points)
    if (p.allFinite()) finite.push_back(p);
  if (finite.size() < o.min_points) {
    return fail(std::to_string(finite.size()) + " cloud points, fewer than " + std::to_string(o.min_points) +
                " (the stick out of view?)");
  }
  // Template samples with outward normals; the cloud's normals point to the camera (the
  // visible side faces it), so both are outward.
  open3d::geometry::TriangleMesh mesh;
  mesh.vertices_ = template_surface.vertices;
  for (const Triangle& t : template_surface.triangles) mesh.triangles_.emplace_back(t[0], t[1], t[2]);
  mesh.ComputeTriangleNormals();
  open3d::utility::random::Seed(o.seed);
  const auto template_samples = mesh.SamplePointsUniformly(static_cast<std::size_t>(o.template_samples), true);
  const auto target = template_samples->VoxelDownSample(o.voxel_size);
  open3d::geometry::PointCloud source_full;
  source_full.points_ = finite;
  const auto source = source_full.VoxelDownSample(o.voxel_size);
  source->EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(o.normal_radius_factor * o.voxel_size, 30));
  source->OrientNormalsTowardsCameraLocation(Eigen::Vector3d::Zero());
  const auto feature_param = open3d::geometry::KDTreeSearchParamHybrid(o.feature_radius_factor * o.voxel_size, 100);
  const auto features_start = Clock::now();
  const auto source_fpfh = reg::ComputeFPFHFeature(*source, feature_param);
  const auto target_fpfh = reg::ComputeFPFHFeature(*target, feature_param);
  result.features_ms = ms_since(features_start);

  const auto ransac_start = Clock::now();
  const double distance = o.ransac_distance_factor * o.voxel_size;
  const reg::CorrespondenceCheckerBasedOnEdgeLength edge(o.edge_length_similarity);
  const reg::CorrespondenceCheckerBasedOnDistance close(distance);
  const auto run_ransac = [&](int n) {
    open3d::utility::random::Seed(o.seed);
    return reg::RegistrationRANSACBasedOnFeatureMatching(
        *source, *target, *source_fpfh, *target_fpfh, o.mutual_filter, distance,
        reg::TransformationEstimationPointToPoint(false), n, {edge, close},
        reg::RANSACConvergenceCriteria(o.ransac_iterations, o.ransac_confidence));
  };
  reg::RegistrationResult ransac = run_ransac(o.ransac_n);
  result.ransac_n_used = o.ransac_n;
  if (ransac.correspondence_set_.empty() && o.fallback_ransac_n > 0 && o.fallback_ransac_n != o.ransac_n) {
    ransac = run_ransac(o.fallback_ransac_n);
    result.ransac_n_used = o.fallback_ransac_n;
  }
  result.ransac_ms = ms_since(ransac_start);
  result.ransac_fitness = ransac.fitness_;
  result.ransac_correspondences = ransac.correspondence_set_.size();
  // RANSAC maps cloud -> template; the pose maps template -> camera.
  result.ransac_pose = RigidPose::from_matrix(ransac.transformation_).inverse();
  if (ransac.correspondence_set_.empty()) return fail("RANSAC found no consistent correspondences");

  const auto icp_start = Clock::now();
  CpuIcp icp(o.icp);
  icp.set_surface(template_surface);
  const IcpResult direct = icp.run(finite, result.ransac_pose);
  IcpResult best = direct;
  result.fitness_direct = direct.fitness;
  if (o.try_flipped) {
    const IcpResult turned = icp.run(finite, flipped_about_axis(result.ransac_pose, axis));
    result.fitness_flipped = turned.fitness;
    if (turned.fitness > direct.fitness || (turned.fitness == direct.fitness && turned.rmse < direct.rmse)) {
      best = turned;
      result.flipped = true;
    }
  }
  result.icp_ms = ms_since(icp_start);
  result.pose = best.ok ? best.pose : result.ransac_pose;
  result.fitness = best.fitness;
  result.rmse = best.rmse;
  if (best.fitness < o.min_fitness) {
    return fail("ICP fitness " + std::to_string(best.fitness) + " below " + std::to_string(o.min_fitness) +
                (best.failure.empty() ? "" : " (" + best.failure + ")"));
  }
  result.ok = true;
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
