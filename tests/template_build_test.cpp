// The whole template pipeline on the default procedural stick (about 1 s): counts, check,
// labels, bundle round trip, and the check catching broken tets.
#include "geometry/files.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"
#include "stick_template/surface.h"
#include "template_test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <numbers>

namespace sb {
namespace {

// Built once per test process (ctest runs each test in its own).
const StickTemplate& procedural_template() {
  static const StickTemplate stick = build_template(make_procedural_stick({})).stick;
  return stick;
}

double along_axis(const TemplateLabels& l, const Vec3& p) { return (p - l.butt_end).dot(l.axis_direction); }

TEST(TemplateBuild, ProceduralStickCountsAndCheck) {
  const StickTemplate& t = procedural_template();
  EXPECT_GE(t.surface.vertices.size(), 2000u);
  EXPECT_LE(t.surface.vertices.size(), 2400u);
  // The reference system got 6,100 to 7,100 tets; this stick's thin blade gives fewer per
  // vertex (about 2.55).
  EXPECT_GE(t.volume.tets.size(), 5000u);
  EXPECT_LE(t.volume.tets.size(), 8000u);
  EXPECT_EQ(t.volume.vertices, t.surface.vertices);
  const TemplateCheck check = check_template(t);
  EXPECT_TRUE(check.ok) << (check.problems.empty() ? "" : check.problems.front());
}

// At 10k vertices TetGen's flips-only run leaves 3 slivers the FEM rejects as flat; the rerun
// with more flipping leaves none (bench --sweep needs this size).
TEST(TemplateBuild, TenThousandVerticesHasNoTetTheFemRejects) {
  TemplateOptions o;
  o.remesh.target_vertices = 10000;
  const StickTemplate t = build_template(make_procedural_stick({}), o).stick;
  std::size_t flat = 0;
  const auto& x = t.volume.vertices;
  for (const Tet& k : t.volume.tets) flat += !(tet_shape_ratio(x[k[0]], x[k[1]], x[k[2]], x[k[3]]) > kFlatTetRatio);
  EXPECT_EQ(flat, 0u) << "of " << t.volume.tets.size();
  EXPECT_TRUE(check_template(t).ok);
  o.tetgen.sliver_switches.clear();
  try {
    build_template(make_procedural_stick({}), o);
    ADD_FAILURE() << "without the rerun the slivers stay, and the builder must say so";
  } catch (const TemplateError& e) {
    EXPECT_NE(std::string(e.what()).find("flat tets"), std::string::npos) << e.what();
  }
}

// What the build makes of a mesh, all of it: equal templates come from equal meshes.
void expect_same_template(const StickTemplate& a, const StickTemplate& b) {
  EXPECT_EQ(a.surface.vertices, b.surface.vertices);
  EXPECT_EQ(a.surface.triangles, b.surface.triangles);
  EXPECT_EQ(a.volume.vertices, b.volume.vertices);
  EXPECT_EQ(a.volume.tets, b.volume.tets);
  EXPECT_EQ(to_json(a.labels), to_json(b.labels));
}

// Issue 19.5: a CAD export whose end caps are wound against the tube is mended, with a
// warning, into the template of the corrected mesh.
TEST(TemplateBuild, CapsWoundAgainstTheTubeAreTurnedOutward) {
  const TriangleMesh bad = test::with_caps_flipped(make_procedural_stick({}));
  ASSERT_GT(analyse_surface(bad).misoriented_edges, 0);
  std::vector<std::string> said;
  TemplateOptions o;
  o.warning = [&](const std::string& w) { said.push_back(w); };
  const TemplateBuild build = build_template(bad, o);
  expect_same_template(build.stick, procedural_template());
  ASSERT_EQ(build.report.warnings.size(), 1u);
  EXPECT_NE(build.report.warnings[0].find("not consistently oriented: turned 96 of"), std::string::npos)
      << build.report.warnings[0];
  EXPECT_EQ(said, build.report.warnings);
  EXPECT_FALSE(build.report.flipped_input);
}

// Issue 19.5: a stray speck beside the stick is dropped, with a warning naming both parts'
// sizes, and the stick gives the template it gives alone.
TEST(TemplateBuild, StrayPartIsDroppedWithAWarning) {
  const TriangleMesh stick = make_procedural_stick({});
  const TemplateBuild build = build_template(test::with_stray_part_first(stick));
  expect_same_template(build.stick, procedural_template());
  ASSERT_EQ(build.report.warnings.size(), 1u);
  const std::string& w = build.report.warnings[0];
  EXPECT_EQ(w.find("mesh has 2 separate parts: kept the largest (99."), 0u) << w;
  EXPECT_NE(w.find("% of the area, " + std::to_string(stick.triangles.size()) + " triangles) and dropped 1 (0."),
            std::string::npos)
      << w;
  EXPECT_NE(w.find("% of the area, 8 triangles)"), std::string::npos) << w;
}

TEST(TemplateBuild, LabelsFitTheProceduralStick) {
  const StickParams p;
  const StickTemplate& t = procedural_template();
  const TemplateLabels& l = t.labels;
  const auto& x = t.surface.vertices;
  // Axis along +x from the butt at x = 0; blade toward -y; the shaft ends near the hosel.
  EXPECT_GT(l.axis_direction.dot(Vec3::UnitX()), 0.9999);
  EXPECT_NEAR(l.butt_end.x(), 0, 0.002);
  EXPECT_NEAR(l.shaft_length, p.shaft_length, 0.05 * p.shaft_length);
  EXPECT_GT(l.blade_direction.dot(-Vec3::UnitY()), 0.99);
  EXPECT_GT(std::abs(l.plane_normal.z()), 0.99);
  EXPECT_GT(l.blade_end.x(), p.shaft_length + 0.2);

  // Blade vertices lie at the blade end, shaft vertices before it.
  for (std::int32_t v : l.blade_vertices) EXPECT_GT(along_axis(l, x[v]), 0.9 * l.shaft_length);
  for (std::int32_t v : l.shaft_vertices) EXPECT_LT(along_axis(l, x[v]), l.shaft_length + 1e-9);
  EXPECT_EQ(l.shaft_vertices.size() + l.blade_vertices.size(), x.size());

  // The constraint line runs butt to hosel along one side face (z = +-depth/2, less toward
  // the tapered hosel), near its centre line.
  ASSERT_GT(l.constraint_line.size(), 100u);
  const double side = l.constraint_normal.z() > 0 ? 1 : -1;
  for (std::size_t i = 0; i < l.constraint_line.size(); ++i) {
    const Vec3& v = x[l.constraint_line[i]];
    EXPECT_NEAR(side * v.z(), p.shaft_depth / 2, (p.shaft_depth - p.hosel_depth) / 2 + 1e-4);
    EXPECT_LT(std::abs(v.y()), p.shaft_width / 2 - p.shaft_corner_radius + 1e-9);
    EXPECT_NEAR(l.constraint_line_offsets[i], side * v.z(), 1e-3);
    if (i > 0) {
      EXPECT_GT(v.x(), x[l.constraint_line[i - 1]].x());
    }
  }
  EXPECT_NEAR(l.constraint_offset, p.shaft_depth / 2, 1e-3);
  EXPECT_GE(l.constraint_strip.size(), l.constraint_line.size());

  // Marker frames A, B, C from high (near the butt) to low, at their fractions.
  ASSERT_EQ(l.markers.size(), 3u);
  const char* names[] = {"A", "B", "C"};
  for (std::size_t k = 0; k < 3; ++k) {
    const MarkerFrame& m = l.markers[k];
    EXPECT_EQ(m.name, names[k]);
    EXPECT_NEAR(along_axis(l, x[m.vertices[0]]), m.fraction * l.shaft_length, 0.015);
    // Within the mesh's resolution (vertices about 10 mm apart, 60 mm between them).
    EXPECT_GT(marker_frame_rotation(m, x).col(0).dot(l.axis_direction), std::cos(6 * std::numbers::pi / 180));
  }
  EXPECT_LT(along_axis(l, x[l.markers[0].vertices[0]]), along_axis(l, x[l.markers[2].vertices[0]]));
}

TEST(TemplateBuild, BendAngleBetweenMarkerFrames) {
  const StickTemplate& t = procedural_template();
  const TemplateLabels& l = t.labels;
  // Bend everything below the middle of B and C by 20 degrees about the stick-plane normal.
  const double hinge = (l.markers[1].fraction + l.markers[2].fraction) / 2 * l.shaft_length;
  const Vec3 pivot = l.butt_end + hinge * l.axis_direction;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(20 * std::numbers::pi / 180, l.plane_normal).toRotationMatrix();
  std::vector<Vec3> bent = t.surface.vertices;
  for (Vec3& p : bent)
    if (along_axis(l, p) > hinge) p = pivot + r * (p - pivot);
  const auto angle = [&](int a, int b) {
    const auto& rest = t.surface.vertices;
    return bend_angle(marker_frame_rotation(l.markers[a], rest), marker_frame_rotation(l.markers[b], rest),
                      marker_frame_rotation(l.markers[a], bent), marker_frame_rotation(l.markers[b], bent));
  };
  EXPECT_NEAR(angle(0, 1), 0, 1e-9);
  EXPECT_NEAR(angle(0, 2), 20 * std::numbers::pi / 180, 1e-4);
}

TEST(TemplateBuild, SaveLoadRoundTrip) {
  const StickTemplate& t = procedural_template();
  const auto dir = test::scratch_dir("roundtrip") / "bundle";
  save_template(dir, t);
  for (const char* f : {"template.json", "surface.ply", "volume.node", "volume.ele", "labels.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  const StickTemplate u = load_template(dir);
  EXPECT_EQ(u.surface.vertices, t.surface.vertices);
  EXPECT_EQ(u.surface.triangles, t.surface.triangles);
  EXPECT_EQ(u.volume.vertices, t.volume.vertices);
  EXPECT_EQ(u.volume.tets, t.volume.tets);
  EXPECT_EQ(u.labels.constraint_line, t.labels.constraint_line);
  EXPECT_EQ(u.labels.blade_vertices, t.labels.blade_vertices);
  EXPECT_EQ(u.labels.markers.size(), t.labels.markers.size());
  EXPECT_EQ(u.labels.markers[2].vertices, t.labels.markers[2].vertices);
  EXPECT_EQ(u.labels.constraint_offset, t.labels.constraint_offset);
  EXPECT_TRUE(check_template(u).ok);
}

TEST(TemplateBuild, LoadNamesWhatIsMissing) {
  const auto dir = test::scratch_dir("missing");
  try {
    load_template(dir);
    FAIL() << "loaded an empty directory";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("no template.json"), std::string::npos) << e.what();
  }
}

bool has_problem(const TemplateCheck& c, const std::string& text) {
  return std::any_of(c.problems.begin(), c.problems.end(),
                     [&](const std::string& p) { return p.find(text) != std::string::npos; });
}

TEST(TemplateBuild, CheckCatchesBrokenTets) {
  StickTemplate flipped = procedural_template();
  std::swap(flipped.volume.tets[7][0], flipped.volume.tets[7][1]);
  TemplateCheck c = check_template(flipped);
  EXPECT_FALSE(c.ok);
  EXPECT_TRUE(has_problem(c, "1 tets have zero or negative volume"));

  StickTemplate extra = procedural_template();
  extra.volume.vertices.push_back(Vec3(0.5, 0, 0));
  extra.volume.tets.push_back({0, 1, 2, static_cast<std::int32_t>(extra.volume.vertices.size() - 1)});
  c = check_template(extra);
  EXPECT_FALSE(c.ok);
  EXPECT_TRUE(has_problem(c, "tet mesh has 2"));

  StickTemplate dropped = procedural_template();
  dropped.volume.tets.erase(dropped.volume.tets.begin() + 3);
  c = check_template(dropped);
  EXPECT_FALSE(c.ok);
  EXPECT_TRUE(has_problem(c, "is not the surface"));

  EXPECT_THROW(save_template(test::scratch_dir("broken") / "bundle", flipped), TemplateError);
  EXPECT_FALSE(std::filesystem::exists(test::scratch_dir("broken") / "bundle"));
}

}  // namespace
}  // namespace sb
