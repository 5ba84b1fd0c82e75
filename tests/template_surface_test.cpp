// Fast unit tests: surface checks, stick parameters, the procedural sweep, tetgen on a tiny
// solid, marker frames. No remeshing of a whole stick here.
#include "stick_template/labels.h"
#include "stick_template/procedural.h"
#include "stick_template/remesh.h"
#include "stick_template/surface.h"
#include "stick_template/template_error.h"
#include "stick_template/tetgen.h"
#include "template_test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <numbers>

namespace sb {
namespace {

std::string error_of(const auto& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TemplateSurface, ClosedOctahedronPasses) {
  const TriangleMesh m = test::octahedron();
  EXPECT_TRUE(analyse_surface(m).closed());
  EXPECT_GT(enclosed_volume(m), 0);
  EXPECT_NO_THROW(require_closed(m));
}

// Issue 14.6: a stick and a shifted copy of it is closed piece by piece, but no stick.
TEST(TemplateSurface, SeparatePartsAreNamed) {
  TriangleMesh two = test::octahedron();
  const TriangleMesh one = two;
  const auto offset = static_cast<std::int32_t>(one.vertices.size());
  for (const Vec3& v : one.vertices) two.vertices.push_back(v + Vec3(5, 0, 0));
  for (Triangle t : one.triangles) {
    for (auto& corner : t) corner += offset;
    two.triangles.push_back(t);
  }
  const SurfaceTopology topo = analyse_surface(two);
  EXPECT_EQ(topo.parts, 2);
  EXPECT_TRUE(topo.closed());
  EXPECT_NE(topo.stick_problem().find("2 separate parts"), std::string::npos) << topo.stick_problem();
  EXPECT_EQ(analyse_surface(one).parts, 1);
  EXPECT_EQ(analyse_surface(one).stick_problem(), "");
}

// Issue 19.5: parts of similar size are refused with their sizes; prepare_stick_surface keeps
// one part only when the others are strays.
TEST(TemplateSurface, SimilarPartsAreRefusedWithTheirSizes) {
  const TriangleMesh one = test::octahedron();
  TriangleMesh two = test::with_stray_part_first(one);
  for (std::size_t i = 0; i < 6; ++i) two.vertices[i] = one.vertices[i] + Vec3(5, 0, 0);
  EXPECT_EQ(error_of([&] { prepare_stick_surface(two); }),
            "mesh has 2 separate parts (50.0% of the area, 8 triangles; 50.0%, 8 triangles): a stick is one closed "
            "surface; join the parts or delete all but the stick");
  const std::vector<TriangleMesh> parts = split_parts(test::with_stray_part_first(one));
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].vertices, one.vertices);  // the larger first, in its own vertex order
  EXPECT_EQ(parts[0].triangles, one.triangles);
  EXPECT_EQ(parts[1].vertices.size(), 6u);
}

// Issue 19.5: orientation is mended whichever side the walk starts on.
TEST(TemplateSurface, OrientOutwardTurnsTheTrianglesThatDisagree) {
  const TriangleMesh stick = make_procedural_stick({});
  TriangleMesh caps = test::with_caps_flipped(stick);
  EXPECT_GT(analyse_surface(caps).misoriented_edges, 0);
  EXPECT_EQ(orient_outward(caps), 2 * StickParams{}.section_points);
  EXPECT_EQ(caps.triangles, stick.triangles);

  // The tube inward, the caps outward: the walk from the tube finds the whole facing in.
  TriangleMesh tube = stick;
  for (Triangle& t : tube.triangles) std::swap(t[1], t[2]);
  tube = test::with_caps_flipped(tube);
  EXPECT_EQ(orient_outward(tube), static_cast<int>(stick.triangles.size()) - 2 * StickParams{}.section_points);
  EXPECT_EQ(tube.triangles, stick.triangles);

  const StickSurface s = prepare_stick_surface(test::with_caps_flipped(stick));
  EXPECT_EQ(s.mesh.triangles, stick.triangles);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_EQ(s.warnings[0], "mesh is not consistently oriented: turned 96 of " + std::to_string(stick.triangles.size()) +
                               " triangles so that all face outward");
  EXPECT_FALSE(s.flipped);
}

// Issue 14.8: the bend angles need marker frames A, B and C.
TEST(TemplateLabels, FewerThanThreeMarkersAreRefused) {
  LabelOptions o;
  o.marker_fractions = {0.5};
  EXPECT_NE(error_of([&] { validate(o); }).find("3 to 26 marker fractions"), std::string::npos);
  o.marker_fractions = {0.2, 0.5};
  EXPECT_NE(error_of([&] { validate(o); }).find("not 2"), std::string::npos);
  o.marker_fractions = {0.2, 0.5, 0.8};
  EXPECT_EQ(error_of([&] { validate(o); }), "(no error)");
}

TEST(TemplateSurface, HoleAndFlipAreNamed) {
  TriangleMesh open = test::octahedron();
  open.triangles.pop_back();
  EXPECT_EQ(analyse_surface(open).boundary_edges, 3);
  EXPECT_EQ(error_of([&] { require_closed(open); }), "mesh is not closed: 3 boundary edges");

  TriangleMesh flipped = test::octahedron();
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  EXPECT_EQ(analyse_surface(flipped).misoriented_edges, 3);
  EXPECT_NE(error_of([&] { require_closed(flipped); }).find("not consistently oriented"), std::string::npos);
}

TEST(TemplateSurface, WeldJoinsTriangleSoup) {
  // STL stores each triangle with its own corners.
  const TriangleMesh m = test::octahedron();
  TriangleMesh soup;
  for (const Triangle& t : m.triangles) {
    const auto base = static_cast<std::int32_t>(soup.vertices.size());
    for (std::int32_t v : t) soup.vertices.push_back(m.vertices[v]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  EXPECT_FALSE(analyse_surface(soup).closed());
  const TriangleMesh welded = weld_coincident_vertices(soup);
  EXPECT_EQ(welded.vertices.size(), 6u);
  EXPECT_TRUE(analyse_surface(welded).closed());
}

TEST(TemplateParams, JsonRoundTripAndErrors) {
  StickParams p;
  p.blade_curve = 0.015;
  p.section_points = 40;
  const StickParams q = stick_params_from_json(to_json(p));
  EXPECT_EQ(q.blade_curve, 0.015);
  EXPECT_EQ(q.section_points, 40);
  EXPECT_EQ(stick_params_from_json(nlohmann::json::parse(R"({"shaft_length": 1.3})")).shaft_length, 1.3);
  EXPECT_NE(error_of([] { stick_params_from_json(nlohmann::json::parse(R"({"shaft_lenght": 1.3})")); })
                .find("unknown key \"shaft_lenght\""),
            std::string::npos);
  StickParams bad;
  bad.lie_angle_deg = 80;
  EXPECT_NE(error_of([&] { validate(bad); }).find("lie_angle_deg"), std::string::npos);
}

TEST(TemplateProcedural, ClosedGenusZeroOutwardAndStickSized) {
  const StickParams p;
  const TriangleMesh m = make_procedural_stick(p);
  const SurfaceTopology topo = analyse_surface(m);
  EXPECT_TRUE(topo.closed()) << topo.problem();
  // Euler characteristic 2: V - E + F with E = 3F/2.
  EXPECT_EQ(static_cast<long>(m.vertices.size()) - static_cast<long>(m.triangles.size()) / 2, 2);
  EXPECT_GT(enclosed_volume(m), 0);
  Vec3 lo = m.vertices[0], hi = lo;
  for (const Vec3& v : m.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // Shaft along +x from the butt at 0; the blade turns toward -y and bows toward +z.
  EXPECT_NEAR(lo.x(), 0, 1e-12);
  EXPECT_GT(hi.x(), p.shaft_length + 0.2);
  EXPECT_LT(hi.x(), p.shaft_length + p.hosel_radius + p.blade_length);
  EXPECT_NEAR(hi.y(), p.shaft_width / 2, 1e-9);
  EXPECT_NEAR(hi.z(), p.blade_curve + p.blade_thickness / 2, 1e-3);
  EXPECT_NEAR(lo.z(), -p.shaft_depth / 2, 1e-9);
}

TEST(TemplateRemesh, RejectsTinyTarget) {
  RemeshOptions o;
  o.target_vertices = 10;
  const std::string e = error_of([&] { remesh_to_vertex_count(test::octahedron(), o); });
  EXPECT_NE(e.find("target of 10 vertices is out of range"), std::string::npos) << e;
}

TEST(TemplateTetgen, FillsOctahedronWithoutNewVertices) {
  const TriangleMesh m = test::octahedron();
  const TetgenResult r = tetrahedralize(m);
  EXPECT_EQ(r.mesh.vertices, m.vertices);
  EXPECT_EQ(r.mesh.tets.size(), 4u);
  for (const Tet& t : r.mesh.tets)
    EXPECT_GT(tet_volume(r.mesh.vertices[t[0]], r.mesh.vertices[t[1]], r.mesh.vertices[t[2]], r.mesh.vertices[t[3]]), 0);
}

TEST(TemplateTetgen, OpenSurfaceIsRefusedClearly) {
  TriangleMesh open = test::octahedron();
  open.triangles.pop_back();
  EXPECT_EQ(error_of([&] { tetrahedralize(open); }), "mesh is not closed: 3 boundary edges");
}

TEST(TemplateTetgen, SelfIntersectingSurfaceGivesTetgensMessage) {
  // Two overlapping octahedra as one surface: closed by indices, but it intersects itself.
  TriangleMesh m = test::octahedron();
  const TriangleMesh second = test::octahedron();
  for (const Vec3& v : second.vertices) m.vertices.push_back(v + Vec3(0.5, 0.1, 0.05));
  for (const Triangle& t : second.triangles) m.triangles.push_back({t[0] + 6, t[1] + 6, t[2] + 6});
  EXPECT_TRUE(self_intersects(m));
  const std::string e = error_of([&] { tetrahedralize(m); });
  EXPECT_NE(e.find("tetgen"), std::string::npos) << e;
}

TEST(TemplateTetgen, MissingProgramIsNamed) {
  TetgenOptions o;
  o.executable = "/nonexistent/tetgen";
  EXPECT_NE(error_of([&] { tetrahedralize(test::octahedron(), o); }).find("cannot run /nonexistent/tetgen"),
            std::string::npos);
}

TEST(TemplateMarkers, BendAngleIgnoresTwistAndRigidMotion) {
  const std::vector<Vec3> x = {{0, 0, 0}, {0.04, 0, 0}, {0, 0.015, 0}};
  const MarkerFrame f{"A", 0.25, {0, 1, 2}};
  const Eigen::Matrix3d a = marker_frame_rotation(f, x);
  EXPECT_TRUE(a.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  const double angle = 25 * std::numbers::pi / 180;
  // Bend by 25 degrees about z, then twist about the new shaft direction and move.
  const Eigen::Matrix3d bend = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d twist = Eigen::AngleAxisd(0.3, bend * Vec3::UnitX()).toRotationMatrix();
  std::vector<Vec3> y;
  for (const Vec3& p : x) y.push_back(twist * bend * p + Vec3(1, 2, 3));
  EXPECT_NEAR(bend_angle(a, a, a, marker_frame_rotation(f, y)), angle, 1e-12);
  // A rest misalignment between the frames cancels.
  const Eigen::Matrix3d off = Eigen::AngleAxisd(0.1, Vec3::UnitY()).toRotationMatrix();
  EXPECT_NEAR(bend_angle(a, off, a, bend * off), angle, 1e-12);
}

}  // namespace
}  // namespace sb
