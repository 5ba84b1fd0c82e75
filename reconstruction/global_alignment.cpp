// The only file of the library that includes Open3D.
#include "reconstruction/global_alignment.h"

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/utility/Random.h>

#include <omp.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <random>

#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {

namespace reg = open3d::pipelines::registration;
using detail::Clock;

namespace {

// Open3D's RANSAC draws its hypotheses from one shared generator inside an OpenMP loop, so on
// several threads each draw goes to whichever thread asks first and the pose follows the
// threads' timing (a CI run read a shot's first frame 1.5 degrees apart in two runs of one
// process). On one thread the seed alone decides; the loop stops early at its confidence, so
// the second core bought little.
class OneOpenMpThread {
 public:
  OneOpenMpThread() : before_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~OneOpenMpThread() { omp_set_num_threads(before_); }
  OneOpenMpThread(const OneOpenMpThread&) = delete;
  OneOpenMpThread& operator=(const OneOpenMpThread&) = delete;

 private:
  int before_;
};

}  // namespace

RigidPose flipped_about_axis(const RigidPose& pose, const ShaftAxis& axis) {
  RigidPose turn;
  turn.rotation = Eigen::AngleAxisd(M_PI, axis.direction.normalized()).toRotationMatrix();
  turn.translation = axis.origin - turn.rotation * axis.origin;
  return pose * turn;
}

namespace {

// Starting poses from the shaft's line in the cloud: the longest straight run of points (RANSAC
// over point pairs, then least squares), moved off the camera by the shaft's typical radius
// (the cloud sees only its near side); the template's axis laid on it either way round, with
// either end of the run as the butt or the hosel, and rolled in steps about it. Each is scored
// by the share of cloud points near the template; the best few go on to ICP.
std::vector<RigidPose> shaft_line_candidates(const TriangleMesh& surface, const ShaftAxis& axis,
                                             const std::vector<Vec3>& points, const GlobalAlignmentOptions& o) {
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 4000);
  std::vector<Vec3> sample;
  for (std::size_t i = 0; i < points.size(); i += stride) sample.push_back(points[i]);
  const double r = o.shaft_line_distance;
  std::mt19937 rng(static_cast<std::uint32_t>(o.seed));
  std::uniform_int_distribution<std::size_t> pick(0, sample.size() - 1);
  std::size_t best_count = 0;
  Vec3 best_point = Vec3::Zero(), best_direction = Vec3::UnitX();
  for (int it = 0; it < o.shaft_line_iterations; ++it) {
    const Vec3 a = sample[pick(rng)], b = sample[pick(rng)];
    if ((b - a).norm() < 0.25 * axis.length) continue;
    const Vec3 d = (b - a).normalized();
    std::size_t count = 0;
    for (const Vec3& p : sample) count += (p - a).cross(d).squaredNorm() < r * r;
    if (count > best_count) best_count = count, best_point = a, best_direction = d;
  }
  if (best_count < 10) return {};
  std::vector<Vec3> inliers;
  for (const Vec3& p : points)
    if ((p - best_point).cross(best_direction).squaredNorm() < r * r) inliers.push_back(p);
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : inliers) centre += p;
  centre /= static_cast<double>(inliers.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Vec3& p : inliers) scatter += (p - centre) * (p - centre).transpose();
  const Vec3 d = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(2);
  // The longest run of inliers along the line without a gap wider than a hand.
  std::vector<double> t;
  for (const Vec3& p : inliers) t.push_back((p - centre).dot(d));
  std::sort(t.begin(), t.end());
  double run_start = t.front(), best_start = t.front(), best_end = t.front();
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] - t[i - 1] > 0.12) run_start = t[i];
    if (t[i] - run_start > best_end - best_start) best_start = run_start, best_end = t[i];
  }
  // The template's typical shaft radius: the median distance of shaft vertices from the axis.
  const Vec3 a = axis.direction.normalized();
  std::vector<double> radii;
  for (const Vec3& x : surface.vertices) {
    const double s = (x - axis.origin).dot(a);
    if (s > 0 && s < axis.length) radii.push_back(((x - axis.origin) - s * a).norm());
  }
  std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
  const Vec3 line_origin = centre + radii[radii.size() / 2] * centre.normalized();

  struct Scored {
    double score;
    RigidPose pose;
  };
  // Per placement (direction along the line, butt or hosel at the run's end): the two ends
  // of a shaft score alike, and one placement's rolls can crowd out the right one's.
  std::vector<std::vector<Scored>> scored;
  // The rolls are told apart on half the line's sample: 96 exact closest-point searches of
  // 4,000 points took 0.4 s. (On a quarter, slap shot 31 kept another roll and its track changed.)
  std::vector<Vec3> roll_sample;
  for (std::size_t i = 0; i < sample.size(); i += 2) roll_sample.push_back(sample[i]);
  CpuSurfaceCorrespondence closest;
  closest.set_surface(surface);
  const double near = o.icp.max_distance;
  for (int sign : {+1, -1}) {
    const Vec3 direction = sign * d;
    const Eigen::Matrix3d onto = Eigen::Quaterniond::FromTwoVectors(a, direction).toRotationMatrix();
    // The butt at the run's start, or the hosel at its end.
    const double start_t = sign > 0 ? best_start : -best_end, end_t = sign > 0 ? best_end : -best_start;
    for (double butt_t : {start_t, end_t - axis.length}) {
      scored.emplace_back();
      for (int step = 0; step < o.shaft_line_roll_steps; ++step) {
        RigidPose pose;
        pose.rotation = Eigen::AngleAxisd(2 * M_PI * step / o.shaft_line_roll_steps, direction).toRotationMatrix() * onto;
        pose.translation = line_origin + butt_t * direction - pose.rotation * axis.origin;
        // Only whether a point is within `near` counts: farther ones are left without a search.
        const CorrespondenceResult c = closest.run(roll_sample, pose, nullptr, near);
        std::size_t hits = 0;
        for (const SurfacePoint& q : c.closest) hits += q.distance < near;
        scored.back().push_back({static_cast<double>(hits), pose});
      }
    }
  }
  std::vector<RigidPose> out;
  for (std::vector<Scored>& placement : scored) {
    std::sort(placement.begin(), placement.end(), [](const Scored& x, const Scored& y) { return x.score > y.score; });
    for (std::size_t i = 0; i < placement.size() && i < static_cast<std::size_t>(o.shaft_line_refined); ++i)
      out.push_back(placement[i].pose);
  }
  return out;
}

}  // namespace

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
    const OneOpenMpThread one_thread;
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
  const auto icp_start = Clock::now();
  // The candidates: FPFH's pose and its turn about the shaft, and the shaft line's.
  struct Candidate {
    RigidPose pose;
    std::string method;
    bool flipped = false;
    double coarse_fitness = -1;
  };
  std::vector<Candidate> candidates;
  const bool fpfh = !ransac.correspondence_set_.empty();
  if (fpfh) {
    candidates.push_back({result.ransac_pose, "fpfh"});
    if (o.try_flipped) candidates.push_back({flipped_about_axis(result.ransac_pose, axis), "fpfh", true});
  }
  // FPFH features along a plain shaft all look alike, and a wrong FPFH pose can score above
  // min_fitness on a cloud that holds the player too; the shaft's line in the cloud gives
  // candidates of its own, and the best fitness of all wins.
  if (o.shaft_line_candidates)
    for (const RigidPose& c : shaft_line_candidates(template_surface, axis, finite, o)) candidates.push_back({c, "shaft line"});
  // Each is ranked by a coarse ICP (a share of the points, few iterations), and only the best
  // few refined in full from where they started: ten full refinements took 1.7 of a slap shot's
  // 1.9 s first frame.
  std::vector<Vec3> coarse_points;
  const std::size_t stride = std::max(1, o.coarse_point_stride);
  for (std::size_t i = 0; i < finite.size(); i += stride) coarse_points.push_back(finite[i]);
  IcpOptions coarse_options = o.icp;
  coarse_options.max_iterations = std::min(o.icp.max_iterations, o.coarse_iterations);
  CpuIcp coarse(coarse_options);
  coarse.set_surface(template_surface);
  for (Candidate& c : candidates) c.coarse_fitness = coarse.run(coarse_points, c.pose).fitness;
  if (fpfh) result.fitness_direct = candidates[0].coarse_fitness;
  if (fpfh && o.try_flipped) result.fitness_flipped = candidates[1].coarse_fitness;
  std::vector<std::size_t> order(candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return candidates[a].coarse_fitness > candidates[b].coarse_fitness;
  });
  // The bound is applied below, to the best; here every refinement keeps its pose.
  IcpOptions refine_options = o.icp;
  refine_options.min_fitness = 0;
  CpuIcp icp(refine_options);
  icp.set_surface(template_surface);
  IcpResult best;
  best.fitness = -1;
  for (std::size_t k = 0; k < order.size() && k < static_cast<std::size_t>(std::max(1, o.refined_in_full)); ++k) {
    const Candidate& c = candidates[order[k]];
    const IcpResult r = icp.run(finite, c.pose);
    if (r.fitness > best.fitness || (r.fitness == best.fitness && r.rmse < best.rmse)) {
      best = r;
      result.method = c.method;
      result.flipped = c.flipped;
    }
  }
  result.icp_ms = ms_since(icp_start);
  if (best.fitness < 0) return fail("RANSAC found no consistent correspondences and no shaft line was found");
  result.pose = best.ok ? best.pose : result.ransac_pose;
  result.refined = best.ok;
  result.fitness = best.fitness;
  result.rmse = best.rmse;
  const double bound = std::max(o.min_fitness, o.icp.min_fitness);
  if (best.fitness < bound)
    return fail("ICP fitness " + std::to_string(best.fitness) + " below " + std::to_string(bound) +
                (best.failure.empty() ? "" : " (" + best.failure + ")"));
  result.ok = true;
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
