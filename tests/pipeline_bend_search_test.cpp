// The bend search after ICP: a stick springing back between frames is found by how much of its
// shaft the cloud covers, with the player's gloves in the cloud; a shape that is right stays
// as it is. And the coverage fit it rests on. Then the GPU search against it on the same input
// (lavapipe in CI). No shot.
#include "pipeline/bend_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "analysis/bend_angles.h"
#include "geometry/rigid_fit.h"
#include "compute_shaders/bend_search.h"
#include "pipeline/parity.h"
#include "reconstruction/coverage.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/icp.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"
#include "synth/stick_motion.h"

namespace {

using sb::BendSearchResult;
using sb::RigidPose;
using sb::Vec3;
using sb::testing::procedural_template;

constexpr double kDeg = M_PI / 180;

std::vector<Vec3> posed(const std::vector<Vec3>& points, const RigidPose& pose) {
  std::vector<Vec3> out;
  for (const Vec3& p : points) out.push_back(pose.apply(p));
  return out;
}

// The stick bent to `ac_deg` between marker frames A and C, in front of the camera.
std::vector<Vec3> bent_in_view(double ac_deg) {
  const sb::StickTemplate& stick = procedural_template();
  const std::vector<Vec3> bent =
      sb::synth::bend_stick(stick.surface.vertices, stick.labels, sb::synth::shot_preset("slapshot"), ac_deg * kDeg);
  return posed(bent, sb::testing::viewing_pose(stick.labels));
}

double shaft_rms_mm(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  const auto& shaft = procedural_template().labels.shaft_vertices;
  double sum = 0;
  for (const std::int32_t v : shaft) sum += (a[static_cast<std::size_t>(v)] - b[static_cast<std::size_t>(v)]).squaredNorm();
  return 1000 * std::sqrt(sum / static_cast<double>(shaft.size()));
}

// Where the shaft of `shape` is at `s` m from the butt: its vertices' centroid there.
Vec3 shaft_point(const std::vector<Vec3>& shape, double s) {
  const sb::TemplateLabels& labels = procedural_template().labels;
  Vec3 sum = Vec3::Zero();
  int count = 0;
  for (const std::int32_t v : labels.shaft_vertices) {
    const Vec3& rest = procedural_template().surface.vertices[static_cast<std::size_t>(v)];
    if (std::abs((rest - labels.butt_end).dot(labels.axis_direction.normalized()) - s) < 0.01)
      sum += shape[static_cast<std::size_t>(v)], ++count;
  }
  return sum / count;
}

// The camera's view of `truth` (1 mm noise) and a glove at each hand: 800 points on a 5 cm
// sphere around the shaft 8 cm and 60 cm from the butt.
std::vector<Vec3> cloud_with_gloves(const std::vector<Vec3>& truth) {
  std::vector<Vec3> cloud =
      sb::testing::visible_cloud({truth, procedural_template().surface.triangles}, RigidPose{}, 6000, 1e-3, 5);
  std::mt19937 rng(9);
  std::normal_distribution<double> gauss(0, 1);
  for (const double s : {0.08, 0.60}) {
    const Vec3 centre = shaft_point(truth, s);
    for (int i = 0; i < 800; ++i) cloud.push_back(centre + 0.05 * Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized());
  }
  return cloud;
}

// The last frame's shape as rigid ICP would leave it on this frame: moved onto it in the
// least-squares sense, so its bend is off at both ends.
std::vector<Vec3> rigidly_onto(const std::vector<Vec3>& shape, const std::vector<Vec3>& truth) {
  return posed(shape, sb::fit_rigid(shape, truth));
}

TEST(BendSearch, FindsTheStickSpringingBack) {
  // The first frame after release on a synthetic slap shot: A-C 26.2 -> 19.3 degrees.
  const std::vector<Vec3> truth = bent_in_view(19.3);
  const std::vector<Vec3> last = rigidly_onto(bent_in_view(26.2), truth);
  const BendSearchResult r = sb::search_bend(procedural_template(), last, cloud_with_gloves(truth));
  EXPECT_LT(r.scale, 1.0);
  EXPECT_GT(r.scale, 0.6);
  EXPECT_GT(r.seen_vertices, 0u);
  EXPECT_LT(r.seen_vertices, procedural_template().labels.shaft_vertices.size()) << "only the side facing the camera";
  const double before = shaft_rms_mm(last, truth), after = shaft_rms_mm(r.shape, truth);
  EXPECT_LT(after, 0.5 * before) << "shaft RMS " << before << " mm as ICP left it, " << after << " mm chosen";
  const double ac = sb::bend_angles(procedural_template(), r.shape).ac_deg;
  std::cout << "bend search: scale " << r.scale << ", A-C " << ac << " deg (truth 19.3), shaft RMS " << before
            << " mm as ICP left it, " << after << " mm chosen\n";
  EXPECT_NEAR(ac, 19.3, 3.0) << "a candidate of the search's grid, the passes refine it";
}

TEST(BendSearch, KeepsAShapeThatIsRight) {
  const std::vector<Vec3> truth = bent_in_view(15.0);
  const BendSearchResult r = sb::search_bend(procedural_template(), truth, cloud_with_gloves(truth));
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_LT(shaft_rms_mm(r.shape, truth), 1.0);
  EXPECT_GT(r.covered, r.seen_vertices / 2);
}

TEST(BendSearch, NoScalesOrACloudOfNothingLeaveTheShape) {
  const std::vector<Vec3> truth = bent_in_view(10.0);
  sb::BendSearchOptions off;
  off.scales.clear();
  EXPECT_EQ(sb::search_bend(procedural_template(), truth, cloud_with_gloves(truth), off).shape, truth);
  const BendSearchResult empty = sb::search_bend(procedural_template(), truth, {});
  EXPECT_EQ(empty.covered, 0u);
  EXPECT_EQ(empty.scale, 1.0);
  EXPECT_LT(shaft_rms_mm(empty.shape, truth), 1e-9);
}

TEST(CloudCoverage, FitMovesAShapeOntoTheCloudThatCoversIt) {
  // Points 5 cm apart, the cloud the same points moved 6.3 mm and turned 0.2 degrees: each
  // point's nearest cloud point is its own, so the fit is exact.
  std::vector<Vec3> shape;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) shape.emplace_back(0.05 * i, 0.05 * j, 2.0 + 0.05 * k);
  RigidPose move;
  move.rotation = Eigen::AngleAxisd(0.2 * kDeg, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
  move.translation = Vec3(0.006, -0.002, 0);
  const sb::CloudCoverage coverage(posed(shape, move));
  std::vector<std::int32_t> all(shape.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int32_t>(i);
  // Within one 5 mm reach nothing pairs (every point at least 6 mm off), so nothing moves.
  const sb::CloudCoverage::Fit short_reach = coverage.fit(shape, all, {0.005});
  EXPECT_EQ(short_reach.covered, 0u) << "every point at least 6 mm off";
  EXPECT_TRUE(short_reach.pose.translation.isZero());
  EXPECT_EQ(coverage.fit(shape, all, {0.02}).covered, all.size());
  const sb::CloudCoverage::Fit fit = coverage.fit(shape, all, {0.02, 0.01, 0.005});
  EXPECT_EQ(fit.covered, all.size());
  EXPECT_LT((fit.pose.translation - move.translation).norm(), 1e-12);
  EXPECT_LT((fit.pose.rotation - move.rotation).norm(), 1e-12);
  // Without a roll about z (the bend search's shaft): z turns as the move turns it, and the
  // roll the move has about z is not taken.
  const Vec3 z(0, 0, 1);
  const sb::CloudCoverage::Fit no_roll = coverage.fit(shape, all, {0.02, 0.01, 0.005}, &z);
  EXPECT_LT((no_roll.pose.rotation * z - move.rotation * z).norm(), 1e-6);
  const Eigen::AngleAxisd twist(no_roll.pose.rotation.transpose() *
                                Eigen::Quaterniond::FromTwoVectors(z, no_roll.pose.rotation * z).toRotationMatrix());
  EXPECT_LT(std::abs(twist.angle()), 1e-9) << "no roll about z";
  EXPECT_GT((no_roll.pose.rotation - move.rotation).norm(), 1e-4) << "the move's roll about z is left";
  // A cloud nowhere near: nothing covered, the pose left alone.
  const sb::CloudCoverage far(posed(shape, RigidPose{Eigen::Matrix3d::Identity(), Vec3(1, 0, 0)}));
  const sb::CloudCoverage::Fit none = far.fit(shape, all, {0.02, 0.01});
  EXPECT_EQ(none.covered, 0u);
  EXPECT_TRUE(none.pose.translation.isZero());
}

using BendSearchGpu = sb::gpu::testing::GpuTest;

// Each candidate's score and the chosen shape of the GPU search against search_bend on the same
// input (parity.h's kBendSearchScore and kBendSearchShape), in one submission that reads back
// only the candidates' fits.
void expect_same_search(sb::gpu::Context& context, const std::vector<Vec3>& shape, const RigidPose& pose,
                        const std::vector<Vec3>& cloud, const sb::BendSearchOptions& options = {}) {
  const sb::StickTemplate& stick = procedural_template();
  const BendSearchResult cpu = sb::search_bend(stick, posed(shape, pose), cloud, options);
  sb::GpuBendSearch search(context, stick, options);
  const sb::gpu::GpuCounters before = context.counters();
  const BendSearchResult gpu = search.run(shape, pose, cloud);
  const sb::gpu::GpuCounters one = context.counters() - before;
  EXPECT_EQ(one.submissions, 1u);
  // The fits, and (for this test) the shape the device chose, which ICP's submission leaves there.
  EXPECT_LE(one.bytes_down, (options.scales.size() + 1) * BEND_FIT_DOUBLES * sizeof(double) +
                                4 * sizeof(double) * shape.size());
  EXPECT_EQ(gpu.unsolved_rounds, 0u);
  EXPECT_EQ(gpu.scale, cpu.scale);
  EXPECT_EQ(gpu.seen_vertices, cpu.seen_vertices);
  EXPECT_EQ(gpu.covered, cpu.covered);
  ASSERT_EQ(gpu.candidate_scores.size(), cpu.candidate_scores.size());
  double worst_score = 0, worst_mm = 0;
  for (std::size_t k = 0; k < cpu.candidate_scores.size(); ++k) {
    worst_score = std::max(worst_score, std::abs(gpu.candidate_scores[k] - cpu.candidate_scores[k]));
    EXPECT_TRUE(sb::parity::kBendSearchScore.within(cpu.candidate_scores[k], gpu.candidate_scores[k]))
        << "candidate " << k << ": cpu " << cpu.candidate_scores[k] << ", gpu " << gpu.candidate_scores[k];
  }
  ASSERT_EQ(gpu.shape.size(), cpu.shape.size());
  for (std::size_t i = 0; i < cpu.shape.size(); ++i)
    worst_mm = std::max(worst_mm, 1000 * (gpu.shape[i] - cpu.shape[i]).norm());
  EXPECT_TRUE(sb::parity::kBendSearchShape.within(0, worst_mm)) << worst_mm << " mm";
  // The shape as bend_shape.comp makes it on the device, for the stage after the search.
  double device_mm = 0;
  ASSERT_EQ(search.device_shape().size(), cpu.shape.size());
  for (std::size_t i = 0; i < cpu.shape.size(); ++i)
    device_mm = std::max(device_mm, 1000 * (search.device_shape()[i] - cpu.shape[i]).norm());
  EXPECT_TRUE(sb::parity::kBendSearchShape.within(0, device_mm)) << device_mm << " mm";
  std::cout << "bend search, gpu against cpu: scale " << gpu.scale << " / " << cpu.scale << ", scores within "
            << worst_score << ", shape within " << worst_mm << " mm (made on the device " << device_mm << " mm)\n";
  // Atomic slots put a bucket's points in another order each run; the search ties to the
  // lowest index, so the answer does not move.
  const BendSearchResult again = search.run(shape, pose, cloud);
  EXPECT_EQ(again.shape, gpu.shape);
  EXPECT_EQ(again.candidate_scores, gpu.candidate_scores);
}

TEST_F(BendSearchGpu, MatchesTheReferenceOnTheStickSpringingBack) {
  const std::vector<Vec3> truth = bent_in_view(19.3);
  const std::vector<Vec3> last = bent_in_view(26.2);
  const RigidPose icp = sb::fit_rigid(last, truth);
  expect_same_search(context(), last, icp, cloud_with_gloves(truth));
  // And where the shape is right, turned a little off by ICP's pose.
  RigidPose off;
  off.rotation = Eigen::AngleAxisd(0.3 * kDeg, Vec3(0, 0, 1)).toRotationMatrix();
  off.translation = Vec3(0.002, -0.001, 0.003);
  expect_same_search(context(), truth, off, cloud_with_gloves(truth));
}

// The gpu backend's way: recorded after ICP's iterations in its submission, from the pose ICP
// ends on as the device has it. Against the reference at the pose ICP hands back.
TEST_F(BendSearchGpu, InIcpsSubmissionStartsFromTheDevicesPose) {
  const sb::StickTemplate& stick = procedural_template();
  const std::vector<Vec3> truth = bent_in_view(19.3), last = bent_in_view(26.2);
  const std::vector<Vec3> cloud = cloud_with_gloves(truth);
  sb::GpuIcp icp(context());
  icp.set_surface({last, stick.surface.triangles});
  sb::DeviceCloud on_device(context());
  on_device.set(cloud);
  sb::GpuBendSearch search(context(), stick);
  search.follow(last, on_device);
  const sb::gpu::GpuCounters before = context().counters();
  const sb::IcpResult moved = icp.run_followed(cloud, RigidPose{}, &on_device, &search);
  EXPECT_EQ((context().counters() - before).submissions, 1u);
  ASSERT_TRUE(moved.ok) << moved.failure;
  const BendSearchResult gpu = search.result(moved.pose);
  const BendSearchResult cpu = sb::search_bend(stick, posed(last, moved.pose), cloud);
  EXPECT_EQ(gpu.scale, cpu.scale);
  EXPECT_LT(gpu.scale, 1.0) << "ICP moved the stick rigidly: the search bends it back";
  ASSERT_EQ(gpu.candidate_scores.size(), cpu.candidate_scores.size());
  for (std::size_t k = 0; k < cpu.candidate_scores.size(); ++k)
    EXPECT_TRUE(sb::parity::kBendSearchScore.within(cpu.candidate_scores[k], gpu.candidate_scores[k])) << k;
  double worst_mm = 0;
  for (std::size_t i = 0; i < cpu.shape.size(); ++i) worst_mm = std::max(worst_mm, 1000 * (gpu.shape[i] - cpu.shape[i]).norm());
  EXPECT_TRUE(sb::parity::kBendSearchShape.within(0, worst_mm)) << worst_mm << " mm";
}

TEST_F(BendSearchGpu, NoScalesOrACloudOfNothingLeaveTheShape) {
  const std::vector<Vec3> truth = bent_in_view(10.0);
  sb::BendSearchOptions off;
  off.scales.clear();
  sb::GpuBendSearch no_scales(context(), procedural_template(), off);
  EXPECT_EQ(no_scales.run(truth, RigidPose{}, cloud_with_gloves(truth)).shape, truth);
  expect_same_search(context(), truth, RigidPose{}, {});
}

TEST_F(BendSearchGpu, RefusesOptionsItCannotRun) {
  sb::BendSearchOptions growing;
  growing.reaches = {0.01, 0.02};
  EXPECT_THROW(sb::GpuBendSearch(context(), procedural_template(), growing), std::invalid_argument);
}

}  // namespace
