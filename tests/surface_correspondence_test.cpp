// The CPU closest points and the second pruning (reconstruction/surface_correspondence.h)
// against geometry worked out by hand (a box), and the one-ring search against the exact
// closest point from Embree on the procedural template.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <optional>

#include "geometry/parallel.h"
#include "reconstruction/surface_correspondence.h"
#include "reconstruction_support.h"

namespace sb {
namespace {

using sb::testing::procedural_template;

// Double rounding of coordinates about 2.5 m from the origin is about 5e-16 m; 1e-12 m is far
// above that and far below any real error of a closest point.
constexpr double kExact = 1e-12;

const Vec3 kBoxSize(0.2, 0.1, 0.05);

// An axis-aligned box [0, kBoxSize], two triangles a face, wound outward. Vertex v has
// coordinate k at kBoxSize[k] where bit k of v is set.
TriangleMesh box_mesh() {
  TriangleMesh box;
  for (int v = 0; v < 8; ++v)
    box.vertices.push_back(Vec3((v & 1) * kBoxSize.x(), ((v >> 1) & 1) * kBoxSize.y(), ((v >> 2) & 1) * kBoxSize.z()));
  const Vec3 centre = kBoxSize / 2;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      // The face's corners in a cycle, then turned outward.
      std::array<std::int32_t, 4> q{};
      const int cycle[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int c = 0; c < 4; ++c)
        q[static_cast<std::size_t>(c)] = (side << k) | (cycle[c][0] << i) | (cycle[c][1] << j);
      const auto at = [&](int c) { return box.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(c)])]; };
      if ((at(1) - at(0)).cross(at(2) - at(0)).dot(at(0) - centre) < 0) std::swap(q[1], q[3]);
      box.triangles.push_back({q[0], q[1], q[2]});
      box.triangles.push_back({q[0], q[2], q[3]});
    }
  }
  return box;
}

// Template -> camera: turned and about 2.5 m away, so that run() must undo a real pose.
RigidPose box_pose() {
  RigidPose pose;
  pose.rotation = Eigen::AngleAxisd(0.5, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  pose.translation = Vec3(0.1, -0.2, 2.5);
  return pose;
}

struct Known {
  Vec3 point;                 // the query, template frame
  Vec3 closest;               // on the box
  std::vector<Vec3> normals;  // outward, of the faces the closest point is on
};

// Queries whose answer is plain from the box: off a face (outside and inside), off an edge,
// off a corner.
std::vector<Known> box_queries() {
  const Vec3 s = kBoxSize;
  const Vec3 x = Vec3::UnitX(), y = Vec3::UnitY(), z = Vec3::UnitZ();
  std::vector<Known> q;
  // Off each face, away from its diagonal (which the face's two triangles share), 3 mm out
  // and 3 mm in (the box is 50 mm thick, so inside the nearest face is still this one).
  const Vec3 on_top(0.3 * s.x(), 0.6 * s.y(), s.z()), on_bottom(0.7 * s.x(), 0.2 * s.y(), 0);
  const Vec3 on_left(0, 0.3 * s.y(), 0.8 * s.z()), on_right(s.x(), 0.6 * s.y(), 0.3 * s.z());
  const Vec3 on_front(0.2 * s.x(), 0, 0.7 * s.z()), on_back(0.8 * s.x(), s.y(), 0.4 * s.z());
  for (const auto& [on, n] : std::vector<std::pair<Vec3, Vec3>>{
           {on_top, z}, {on_bottom, -z}, {on_left, -x}, {on_right, x}, {on_front, -y}, {on_back, y}}) {
    q.push_back({on + 0.003 * n, on, {n}});
    q.push_back({on - 0.003 * n, on, {n}});
  }
  // Off the edge where the top meets the right face: 4 mm right and 3 mm up, 5 mm away.
  const Vec3 edge(s.x(), 0.4 * s.y(), s.z());
  q.push_back({edge + Vec3(0.004, 0, 0.003), edge, {x, z}});
  // Off the corner at the far end: (2, 3, 6) mm away, 7 mm.
  q.push_back({s + Vec3(0.002, 0.003, 0.006), s, {x, y, z}});
  // Off the corner at the origin: (-3, -4, 0) mm, 5 mm, in the bottom face's plane.
  q.push_back({Vec3(-0.003, -0.004, 0), Vec3::Zero(), {-x, -y, -z}});
  return q;
}

// Brute force over every triangle: the lowest index among the triangles at the least distance
// (to kExact), the tie the stages promise.
std::int32_t nearest_triangle(const TriangleMesh& m, const Vec3& p) {
  std::vector<double> d;
  for (const Triangle& f : m.triangles)
    d.push_back((p - closest_point_on_triangle(p, m.vertices[static_cast<std::size_t>(f[0])],
                                               m.vertices[static_cast<std::size_t>(f[1])],
                                               m.vertices[static_cast<std::size_t>(f[2])]))
                    .norm());
  const double best = *std::ranges::min_element(d);
  return static_cast<std::int32_t>(std::ranges::find_if(d, [&](double x) { return x <= best + kExact; }) - d.begin());
}

bool is_one_of(const Vec3& n, const std::vector<Vec3>& normals) {
  for (const Vec3& m : normals)
    if ((n - m).norm() < kExact) return true;
  return false;
}

// The box's mesh is what the tests below assume: every triangle's normal is a face's outward
// axis. And its one-rings, which the CPU search walks, are right.
TEST(SurfaceCorrespondence, BoxIsWoundOutward) {
  const TriangleMesh box = box_mesh();
  ASSERT_EQ(box.triangles.size(), 12u);
  const SurfaceModel m = SurfaceModel::from_mesh(box);
  for (std::size_t t = 0; t < box.triangles.size(); ++t) {
    const Triangle& f = box.triangles[t];
    const Vec3 a = box.vertices[static_cast<std::size_t>(f[0])], b = box.vertices[static_cast<std::size_t>(f[1])],
               c = box.vertices[static_cast<std::size_t>(f[2])];
    const Vec3 n = (b - a).cross(c - a).normalized();
    EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, kExact) << "triangle " << t;
    EXPECT_GT(n.dot((a + b + c) / 3 - kBoxSize / 2), 0) << "triangle " << t;
  }
  // The one-rings list, for each vertex, exactly the triangles that have it.
  ASSERT_EQ(m.ring_offsets.size(), box.vertices.size() + 1);
  for (std::size_t v = 0; v < box.vertices.size(); ++v) {
    std::vector<std::uint32_t> having;
    for (std::size_t t = 0; t < box.triangles.size(); ++t)
      if (std::ranges::count(box.triangles[t], static_cast<std::int32_t>(v)) > 0)
        having.push_back(static_cast<std::uint32_t>(t));
    const std::vector<std::uint32_t> ring(m.ring_triangles.begin() + m.ring_offsets[v],
                                          m.ring_triangles.begin() + m.ring_offsets[v + 1]);
    EXPECT_EQ(ring, having) << "vertex " << v;
  }
}

// The one-ring search and Embree against the box by hand, through a pose: the closest point
// (template frame), the distance and the normal to kExact; off a face the normal is that face's,
// off an edge or a corner one of the faces meeting there, and the CPU's triangle is the lowest
// index among those at the least distance.
TEST(SurfaceCorrespondence, BoxGivesTheKnownClosestPoints) {
  const TriangleMesh box = box_mesh();
  const RigidPose pose = box_pose();
  const std::vector<Known> queries = box_queries();
  std::vector<Vec3> camera;
  for (const Known& k : queries) camera.push_back(pose.apply(k.point));
  CpuSurfaceCorrespondence cpu;
  EmbreeClosestPoint exact;
  cpu.set_surface(box);
  exact.set_surface(box);
  const CorrespondenceResult c = cpu.run(camera, pose), e = exact.run(camera, pose);
  ASSERT_EQ(c.closest.size(), queries.size());
  ASSERT_EQ(e.closest.size(), queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const Known& k = queries[i];
    const double distance = (k.point - k.closest).norm();
    for (const auto& [name, r] : {std::pair{"cpu", c.closest[i]}, std::pair{"embree", e.closest[i]}}) {
      EXPECT_NEAR(r.distance, distance, kExact) << name << ", query " << i;
      EXPECT_LT((r.point - k.closest).norm(), kExact) << name << ", query " << i;
      EXPECT_TRUE(is_one_of(r.normal, k.normals)) << name << ", query " << i << ": normal " << r.normal.transpose();
    }
    EXPECT_EQ(c.closest[i].triangle, nearest_triangle(box, k.point)) << "query " << i;
    // closest() is the same search on a template-frame point.
    EXPECT_EQ(cpu.closest(k.point).triangle, c.closest[i].triangle) << "query " << i;
  }
  // The hand values, spelled out for the edge and corners (the last three queries).
  EXPECT_NEAR(c.closest[queries.size() - 3].distance, 0.005, kExact);
  EXPECT_NEAR(c.closest[queries.size() - 2].distance, 0.007, kExact);
  EXPECT_NEAR(c.closest[queries.size() - 1].distance, 0.005, kExact);
}

// Ericson's regions of one triangle: inside, past each edge, past each vertex.
TEST(SurfaceCorrespondence, ClosestPointOnTriangleRegions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const struct {
    Vec3 p, expected;
  } cases[] = {
      {{0.2, 0.3, 0.5}, {0.2, 0.3, 0}},   // above the face
      {{0.2, 0.3, -0.5}, {0.2, 0.3, 0}},  // below it
      {{0.5, -0.2, 0.1}, {0.5, 0, 0}},    // past ab
      {{-0.2, 0.5, 0.1}, {0, 0.5, 0}},    // past ca
      {{1, 1, 0.3}, {0.5, 0.5, 0}},       // past bc
      {{-0.3, -0.4, 0}, a},               // past a
      {{1.5, -0.1, 0.2}, b},              // past b
      {{-0.1, 1.5, -0.2}, c},             // past c
  };
  for (const auto& k : cases)
    EXPECT_LT((closest_point_on_triangle(k.p, a, b, c) - k.expected).norm(), kExact) << k.p.transpose();
}

// The procedural template in view, with both searches set to it.
struct TemplateSearches {
  const StickTemplate& stick = procedural_template();
  RigidPose pose = sb::testing::viewing_pose(stick.labels);
  mutable CpuSurfaceCorrespondence cpu;
  mutable EmbreeClosestPoint exact;
  TemplateSearches() {
    cpu.set_surface(stick.surface);
    exact.set_surface(stick.surface);
  }
};

// On the procedural template, sampled from its camera-facing side with noise of 2 mm (stereo),
// 6 mm and 20 mm (the ICP cut-off), the one-ring search against Embree's exact closest point.
// It is never nearer (it searches a subset of the triangles, with the same double arithmetic).
// It may settle on a farther triangle where the nearest vertices' rings miss the closest one:
// measured for none of the 4000 points at each noise, allowed for 0.1% (4 points), and by at
// most 0.3 mm within 2 x the pruning cut-off. Where it names another triangle at the same
// distance (1.6%, 4.4% and 14% of the points measured) the two are a tie: the closest point,
// the same to kExact, is on an edge or a vertex they share.
TEST(SurfaceCorrespondence, AgreesWithEmbreeOnTheTemplate) {
  const TemplateSearches t;
  for (const double sigma : {0.002, 0.006, 0.02}) {
    const std::vector<Vec3> points = sb::testing::visible_cloud(t.stick.surface, t.pose, 4000, sigma, 12);
    const CorrespondenceResult c = t.cpu.run(points, t.pose), e = t.exact.run(points, t.pose);
    std::size_t farther = 0, ties = 0;
    double worst = 0, tie_apart = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const SurfacePoint &ci = c.closest[i], &ei = e.closest[i];
      EXPECT_GE(ci.distance, ei.distance - kExact) << "point " << i;
      if (ci.distance > ei.distance + kExact) {
        ++farther;
        if (ei.distance < 2 * SurfacePruneOptions{}.max_distance) worst = std::max(worst, ci.distance - ei.distance);
      } else if (ci.triangle != ei.triangle) {
        ++ties;
        tie_apart = std::max(tie_apart, (ci.point - ei.point).norm());
      }
    }
    std::cout << "noise " << sigma * 1000 << " mm, " << points.size() << " pts: cpu " << c.wall_ms << " ms, embree "
              << e.wall_ms << " ms; farther for " << farther << " (by up to " << worst * 1000
              << " mm), another triangle at the same distance for " << ties << " ("
              << 100.0 * static_cast<double>(ties) / static_cast<double>(points.size()) << "%, closest points "
              << tie_apart << " m apart)\n";
    EXPECT_LE(farther, points.size() / 1000) << "noise " << sigma;
    EXPECT_LT(worst, 3e-4) << "noise " << sigma;
    EXPECT_LT(tie_apart, kExact) << "noise " << sigma;
  }
}

// What CPU ICP's shortcuts rest on (icp.h, CpuIcp::Searched): the distance to the nearest
// vertex less the longest edge is never more than the exact distance to the surface (Embree),
// nor so the one-ring search's, for points 0 to 30 cm off the template; and a point moved
// while its candidates still vouch for its nearest vertices keeps them, and the same answer.
// The candidates vouch at least as far as half the gap between the next vertex and the
// CORRESPONDENCE_NEAREST-th (the bound before), and not without end.
TEST(SurfaceCorrespondence, NearestVertexLessLongestEdgeBoundsTheDistance) {
  const TemplateSearches t;
  const SurfaceModel& m = t.cpu.model();
  const double edge = m.longest_edge;
  EXPECT_GT(edge, 0.0);
  std::size_t near_bound = 0, vouched = 0, not_vouched = 0;
  for (const double sigma : {0.005, 0.03, 0.1}) {
    const std::vector<Vec3> points = sb::testing::visible_cloud(t.stick.surface, t.pose, 3000, sigma, 5);
    const CorrespondenceResult e = t.exact.run(points, t.pose);
    const RigidPose to_template = t.pose.inverse();
    for (std::size_t i = 0; i < points.size(); ++i) {
      CpuSurfaceCorrespondence::NearestVertices found;
      found.nearest = -1;
      const Vec3 p = to_template.apply(points[i]);
      const SurfacePoint c = t.cpu.closest(p, &found);
      const double nearest_vertex = found.nearest;
      ASSERT_GE(nearest_vertex, 0.0);
      EXPECT_LE(nearest_vertex - edge, e.closest[i].distance + kExact) << "point " << i;
      EXPECT_LE(nearest_vertex - edge, c.distance + kExact) << "point " << i;
      if (nearest_vertex - edge > 0.5 * e.closest[i].distance) ++near_bound;
      const double last_ring = (m.vertices[found.candidates[CORRESPONDENCE_NEAREST - 1]] - p).norm();
      const double half_gap = 0.499 * (found.outside - last_ring);
      for (const double step : {half_gap, 2 * half_gap, 4 * half_gap}) {
        const Vec3 moved = p + step * Vec3(1, -2, 2).normalized();
        CpuSurfaceCorrespondence::NearestVertices again;
        const SurfacePoint fresh = t.cpu.closest(moved, &again);
        const std::optional<SurfacePoint> reused = t.cpu.closest_from(moved, step, found);
        if (step == half_gap) {
          EXPECT_TRUE(reused.has_value()) << "point " << i;
        }
        if (!reused) {
          ++not_vouched;
          continue;
        }
        ++vouched;
        for (const std::uint32_t v : std::span(again.candidates).first(CORRESPONDENCE_NEAREST))
          EXPECT_NE(std::ranges::find(found.candidates, v), found.candidates.end()) << "point " << i;
        EXPECT_EQ(reused->triangle, fresh.triangle) << "point " << i;
        EXPECT_EQ(reused->point, fresh.point) << "point " << i;
      }
    }
  }
  std::cout << "longest edge " << edge * 1000 << " mm; bound above half the distance for " << near_bound
            << " of 9000 points; candidates vouched on " << vouched << " moves, not on " << not_vouched << "\n";
  EXPECT_GT(near_bound, 1000u);  // not so loose that it never skips a point
  EXPECT_GT(not_vouched, 1000u);  // nor the candidates' vouching
}

// The ring search's bound on the others: every other triangle of the rings is at least that far
// from the point, and the chosen one no farther. And the search from an earlier one's
// candidates (what the CPU ICP runs while they vouch for the nearest vertices) answers as a new
// search does, to the bit, whether it asks only the last choice's triangle (the same rings, the
// triangle still nearer than the others could have come) or the rings again.
TEST(SurfaceCorrespondence, WhileTheChosenTriangleStaysNearerThanTheOthersCouldComeItIsChosenAgain) {
  const TemplateSearches t;
  const SurfaceModel& m = t.cpu.model();
  const auto distance_to = [&](std::int32_t triangle, const Vec3& p) {
    const Triangle& f = m.triangles[static_cast<std::size_t>(triangle)];
    return (p - closest_point_on_triangle(p, m.vertices[static_cast<std::size_t>(f[0])],
                                          m.vertices[static_cast<std::size_t>(f[1])],
                                          m.vertices[static_cast<std::size_t>(f[2])]))
        .norm();
  };
  std::size_t spared = 0, searched_again = 0, not_vouched = 0;
  for (const double sigma : {0.002, 0.005, 0.03}) {
    const std::vector<Vec3> points = sb::testing::visible_cloud(t.stick.surface, t.pose, 3000, sigma, 7);
    const RigidPose to_template = t.pose.inverse();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vec3 p = to_template.apply(points[i]);
      CpuSurfaceCorrespondence::NearestVertices found;
      CpuSurfaceCorrespondence::LastChoice last;
      const SurfacePoint at = t.cpu.closest(p, &found, &last);
      const RingChoice& choice = last.choice;
      ASSERT_GE(choice.triangle, 0) << "point " << i;
      const double chosen = distance_to(choice.triangle, p);
      ASSERT_GE(choice.others, chosen - kExact) << "point " << i;
      EXPECT_LE(at.distance, chosen + kExact) << "point " << i;
      for (const std::uint32_t v : std::span(found.candidates).first(CORRESPONDENCE_NEAREST)) {
        for (std::uint32_t k = m.ring_offsets[v]; k < m.ring_offsets[v + 1]; ++k) {
          const auto other = static_cast<std::int32_t>(m.ring_triangles[k]);
          if (other != choice.triangle) {
            EXPECT_GE(distance_to(other, p), choice.others - kExact) << "point " << i << " triangle " << other;
          }
        }
      }
      const double margin = choice.others - chosen;
      for (const double step : {0.499 * margin, 0.999 * margin, 0.002}) {
        for (const Vec3& direction : {Vec3(1, -2, 2), Vec3(-3, 0, 4), Vec3(0, 1, 0)}) {
          const Vec3 moved = p + step * direction.normalized();
          CpuSurfaceCorrespondence::LastChoice again = last;
          const std::optional<SurfacePoint> reused = t.cpu.closest_from(moved, step, found, &again);
          if (!reused) {
            ++not_vouched;
            continue;
          }
          const SurfacePoint fresh = t.cpu.closest(moved);
          EXPECT_EQ(reused->triangle, fresh.triangle) << "point " << i;
          EXPECT_EQ(reused->point, fresh.point) << "point " << i;
          EXPECT_EQ(reused->distance, fresh.distance) << "point " << i;
          // A search made again records where it was made.
          if (step > 1e-6) ++(again.at == last.at ? spared : searched_again);
        }
      }
    }
  }
  std::cout << spared << " moves of more than 1 um asked only the last triangle, " << searched_again
            << " searched the rings again, " << not_vouched << " left to a new search\n";
  EXPECT_GT(spared, 10000u);  // of 81,000: not so tight that it never spares a search
  EXPECT_GT(searched_again, 1000u);  // and the moves past the bound are tried too
}

// A search bounded to the pruning's cut-off (what the second pruning asks) answers every point
// that lies within it as the unbounded search does, and leaves out only points that Embree's
// exact distance puts beyond it. Embree's tree refitted to a new shape of the same triangles
// answers as one built for that shape.
TEST(SurfaceCorrespondence, BoundedSearchLeavesOutOnlyWhatLiesBeyondItsReach) {
  const TemplateSearches t;
  const double within = SurfacePruneOptions{}.max_distance;
  const std::vector<Vec3> points = sb::testing::visible_cloud(t.stick.surface, t.pose, 4000, 0.03, 21);
  const CorrespondenceResult full = t.cpu.run(points, t.pose), bounded = t.cpu.run(points, t.pose, nullptr, within);
  const CorrespondenceResult exact = t.exact.run(points, t.pose);
  std::size_t inside = 0, beyond = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = exact.closest[i].distance;
    if (d < within - kExact) {
      ++inside;
      EXPECT_EQ(bounded.closest[i].triangle, full.closest[i].triangle) << i;
      EXPECT_EQ(bounded.closest[i].point, full.closest[i].point) << i;
    } else if (d > within + kExact) {
      ++beyond;
      EXPECT_EQ(bounded.closest[i].triangle, -1) << i;
      EXPECT_EQ(bounded.closest[i].distance, within) << i;
    }
  }
  EXPECT_GT(inside, 500u);
  EXPECT_GT(beyond, 500u);

  TriangleMesh bent = t.stick.surface;
  for (Vec3& v : bent.vertices) v.y() += 0.05 * std::sin(2.0 * v.x()) + 0.01 * v.z();
  EmbreeClosestPoint fresh;
  fresh.set_surface(bent);
  t.exact.set_surface(bent);  // refits the tree built for the straight template
  const CorrespondenceResult a = fresh.run(points, t.pose), b = t.exact.run(points, t.pose);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(a.closest[i].triangle, b.closest[i].triangle) << i;
    EXPECT_EQ(a.closest[i].distance, b.closest[i].distance) << i;
  }
}

// The correspondences are the same bit for bit on 1 and on 3 threads.
TEST(SurfaceCorrespondence, TheSameOnAnyThreadCount) {
  const StickTemplate& stick = procedural_template();
  const RigidPose pose = sb::testing::viewing_pose(stick.labels);
  CpuSurfaceCorrespondence cpu;
  cpu.set_surface(stick.surface);
  const std::vector<Vec3> points = sb::testing::visible_cloud(stick.surface, pose, 5000, 0.01, 8);
  set_worker_threads(1);
  const CorrespondenceResult one = cpu.run(points, pose);
  set_worker_threads(3);
  const CorrespondenceResult three = cpu.run(points, pose);
  set_worker_threads(0);
  ASSERT_EQ(one.closest.size(), three.closest.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(one.closest[i].triangle, three.closest[i].triangle) << i;
    EXPECT_EQ(one.closest[i].distance, three.closest[i].distance) << i;
    EXPECT_EQ(one.closest[i].point, three.closest[i].point) << i;
  }
}

// The second pruning keeps the points within max_distance of the aligned box and drops the
// rest, over either correspondence stage: points 0 to 20 mm off the top face (and 5 mm inside),
// the cut-off between 9.9 and 10.1 mm. Kept points carry the face's normal in the camera frame,
// their pixels and their closest box points; distances are reported for every point, up to the cut-off.
TEST(SurfaceCorrespondence, SurfacePruneKeepsThePointsWithinItsCutOff) {
  const TriangleMesh box = box_mesh();
  const RigidPose pose = box_pose();
  const Vec3 on_top(0.3 * kBoxSize.x(), 0.6 * kBoxSize.y(), kBoxSize.z());
  const std::vector<double> heights = {0.0, 0.005, 0.0099, 0.0101, 0.02, -0.005, 0.015};
  PointCloud cloud;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    cloud.points.push_back(pose.apply(on_top + Vec3(0, 0, heights[i])));
    cloud.pixels.push_back({static_cast<std::int32_t>(i), 7});
  }
  CpuSurfaceCorrespondence cpu;
  EmbreeClosestPoint exact;
  cpu.set_surface(box);
  exact.set_surface(box);
  SurfacePruneOptions options;
  options.min_points = 3;
  for (SurfaceCorrespondenceStage* stage : std::initializer_list<SurfaceCorrespondenceStage*>{&cpu, &exact}) {
    const SurfacePruneResult r = SurfacePrune(*stage, options).run(cloud, pose);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_EQ(r.kept, (std::vector<std::uint32_t>{0, 1, 2, 5}));
    ASSERT_EQ(r.distances.size(), heights.size());
    // Distances are floats: half a float ulp at 20 mm is 0.9e-9 m. Past the cut-off the search
    // stops, and gives the cut-off, a lower bound.
    for (std::size_t i = 0; i < heights.size(); ++i)
      EXPECT_NEAR(r.distances[i], std::min(std::abs(heights[i]), options.max_distance), 2e-9) << i;
    ASSERT_EQ(r.cloud.size(), r.kept.size());
    ASSERT_EQ(r.surface.size(), r.kept.size());
    for (std::size_t k = 0; k < r.kept.size(); ++k) {
      EXPECT_EQ(r.cloud.points[k], cloud.points[r.kept[k]]);
      EXPECT_EQ(r.cloud.pixels[k], cloud.pixels[r.kept[k]]);
      EXPECT_LT((r.cloud.normals[k] - pose.rotation * Vec3::UnitZ()).norm(), kExact);
      EXPECT_LT((r.surface[k].point - on_top).norm(), kExact);
    }
  }
  // Another cut-off is honoured: 15.1 mm keeps the 10.1 and 15 mm points too.
  SurfacePruneOptions wider = options;
  wider.max_distance = 0.0151;
  EXPECT_EQ(SurfacePrune(exact, wider).run(cloud, pose).kept, (std::vector<std::uint32_t>{0, 1, 2, 3, 5, 6}));
  // Fewer kept than min_points fails with the reason, as does an empty cloud.
  SurfacePruneOptions strict = options;
  strict.min_points = 5;
  const SurfacePruneResult few = SurfacePrune(cpu, strict).run(cloud, pose);
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.kept.size(), 4u);
  EXPECT_NE(few.failure.find("4 points within"), std::string::npos) << few.failure;
  const SurfacePruneResult empty = SurfacePrune(cpu, options).run(PointCloud{}, pose);
  EXPECT_FALSE(empty.ok);
  EXPECT_NE(empty.failure.find("empty cloud"), std::string::npos) << empty.failure;
  std::cout << "prune: " << few.failure << " | " << empty.failure << "\n";
}

}  // namespace
}  // namespace sb
