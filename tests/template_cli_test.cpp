// `stickbend template` and `stickbend check-template` through CLI11, as main() runs them.
#include "app/template_command.h"
#include "geometry/mesh_io.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"
#include "template_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include <nlohmann/json.hpp>

namespace sb {
namespace {

namespace fs = std::filesystem;

// Parses and runs like main(); returns the error message, empty on success.
std::string run_cli(std::vector<std::string> args) {
  CLI::App app("stickbend");
  app.require_subcommand(1);
  add_template_command(app);
  args.insert(args.begin(), "stickbend");
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last to first
  args.pop_back();
  try {
    app.parse(args);
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

// Nothing at `dir` nor any sibling that could pass for it.
void expect_no_output(const fs::path& dir) {
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& entry : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(entry.path().filename().string().find(dir.filename().string()), std::string::npos) << entry.path();
}

TEST(TemplateCli, ProceduralWritesACheckedTemplate) {
  const fs::path out = test::scratch_dir("cli-ok") / "stick";
  ASSERT_EQ(run_cli({"template", "--procedural", "--out", out.string()}), "");
  const StickTemplate t = load_template(out);
  EXPECT_GE(t.surface.vertices.size(), 2000u);
  EXPECT_LE(t.surface.vertices.size(), 2400u);
  EXPECT_EQ(run_cli({"check-template", out.string()}), "");

  // A truncated tet file fails the check with a clear message.
  {
    std::ofstream(out / "volume.ele") << "1 4 0\n0 0 1 2 3\n";
  }
  EXPECT_NE(run_cli({"check-template", out.string()}).find("counts"), std::string::npos);
}

// An edited labels.json whose indices run past the vertices: every command that loads the
// template stops with the problem named, before anything indexes the surface with them (process
// read past the vertices and crashed).
TEST(TemplateCli, LabelsPastTheVerticesAreRefusedOnLoad) {
  const fs::path out = test::scratch_dir("cli-labels") / "stick";
  ASSERT_EQ(run_cli({"template", "--procedural", "--out", out.string()}), "");
  nlohmann::json labels = nlohmann::json::parse(std::ifstream(out / "labels.json"));
  labels["constraint"]["line"][0] = 100000000;
  std::ofstream(out / "labels.json") << labels.dump();
  try {
    load_template(out);
    ADD_FAILURE() << "load_template took labels past the vertices";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("constraint line indexes vertices that do not exist"), std::string::npos)
        << e.what();
  }
  EXPECT_NE(run_cli({"check-template", out.string()}).find("constraint line indexes vertices"), std::string::npos);
}

// Hand-edited frames and markers: a zero axis crashed process's global alignment, a wrong one
// made every frame fail unexplained, a zero blade direction went unseen. Each is refused on load,
// with what is wrong named.
TEST(TemplateCli, LabelsWithABrokenFrameAreRefusedOnLoad) {
  const fs::path out = test::scratch_dir("cli-frame") / "stick";
  ASSERT_EQ(run_cli({"template", "--procedural", "--out", out.string()}), "");
  const nlohmann::json good = nlohmann::json::parse(std::ifstream(out / "labels.json"));
  const auto refused = [&](const char* what, auto&& edit, const std::string& expected) {
    nlohmann::json labels = good;
    edit(labels);
    std::ofstream(out / "labels.json") << labels.dump();
    const std::string message = run_cli({"check-template", out.string()});
    EXPECT_NE(message.find(expected), std::string::npos) << what << ": " << message;
    EXPECT_THROW(load_template(out), FileError) << what;
  };
  refused("zero axis", [](nlohmann::json& l) { l["axis_direction"] = {0, 0, 0}; }, "axis_direction has length 0");
  refused("zero blade direction", [](nlohmann::json& l) { l["blade_direction"] = {0, 0, 0}; },
          "blade_direction has length 0");
  refused("axis across the shaft", [&](nlohmann::json& l) { l["axis_direction"] = l["blade_direction"]; },
          "not a right-handed frame");
  refused("negative shaft length", [](nlohmann::json& l) { l["shaft_length"] = -1; }, "shaft_length -1");
  refused("marker past the shaft", [](nlohmann::json& l) { l["markers"][2]["fraction"] = 7.5; },
          "marker frame C at fraction 7.5");
  // A unit axis perpendicular to the blade and the normal, but not along the shaft.
  refused("axis along the normal", [&](nlohmann::json& l) {
    const nlohmann::json axis = l["axis_direction"], normal = l["plane_normal"];
    l["axis_direction"] = normal;
    l["plane_normal"] = {-axis[0].get<double>(), -axis[1].get<double>(), -axis[2].get<double>()};
  }, "the shaft does not lie along axis_direction");
  std::ofstream(out / "labels.json") << good.dump();
  EXPECT_EQ(run_cli({"check-template", out.string()}), "");
}

// --help shows the default as [0.25,0.55,0.85]: the markers are taken as a user copies that.
TEST(TemplateCli, MarkersSeparatedByCommas) {
  const fs::path out = test::scratch_dir("cli-markers") / "stick";
  ASSERT_EQ(run_cli({"template", "--procedural", "--markers", "0.2,0.5,0.8", "--out", out.string()}), "");
  const StickTemplate t = load_template(out);
  ASSERT_EQ(t.labels.markers.size(), 3u);
  EXPECT_DOUBLE_EQ(t.labels.markers[0].fraction, 0.2);
  EXPECT_DOUBLE_EQ(t.labels.markers[2].fraction, 0.8);
}

TEST(TemplateCli, ScaleMustBeFinite) {
  const fs::path dir = test::scratch_dir("cli-scale");
  const fs::path mesh = dir / "mesh.ply";
  write_triangle_mesh(mesh, make_procedural_stick(StickParams{}));
  EXPECT_NE(run_cli({"template", "--mesh", mesh.string(), "--scale", "inf", "--out", (dir / "tpl").string()})
                .find("--scale must be a positive finite number"),
            std::string::npos);
  expect_no_output(dir / "tpl");
}

TEST(TemplateCli, TenVerticesFailsWithoutOutput) {
  const fs::path out = test::scratch_dir("cli-ten") / "stick";
  const std::string e = run_cli({"template", "--procedural", "--vertices", "10", "--out", out.string()});
  EXPECT_NE(e.find("target of 10 vertices is out of range"), std::string::npos) << e;
  expect_no_output(out);
}

TEST(TemplateCli, OpenMeshFailsWithoutOutput) {
  const fs::path dir = test::scratch_dir("cli-open");
  TriangleMesh open = make_procedural_stick({});
  open.triangles.resize(open.triangles.size() - 5);
  write_triangle_mesh(dir / "open.ply", open);
  const fs::path out = dir / "stick";
  const std::string e = run_cli({"template", "--mesh", (dir / "open.ply").string(), "--out", out.string()});
  EXPECT_NE(e.find("mesh is not closed"), std::string::npos) << e;
  expect_no_output(out);
}

// Issue 14.6: a stick and a shifted copy of it is no template.
TEST(TemplateCli, MeshOfTwoSeparatePartsFailsWithoutOutput) {
  const fs::path dir = test::scratch_dir("cli-two");
  const TriangleMesh one = make_procedural_stick({});
  TriangleMesh two = one;
  const auto offset = static_cast<std::int32_t>(one.vertices.size());
  for (const Vec3& v : one.vertices) two.vertices.push_back(v + Vec3(0, 0.3, 0));
  for (Triangle t : one.triangles) {
    for (auto& corner : t) corner += offset;
    two.triangles.push_back(t);
  }
  write_triangle_mesh(dir / "two.ply", two);
  const fs::path out = dir / "stick";
  const std::string e = run_cli({"template", "--mesh", (dir / "two.ply").string(), "--out", out.string()});
  // Issue 19.5: neither is a stray, so the message names both parts' sizes.
  const std::string n = std::to_string(one.triangles.size());
  EXPECT_NE(e.find("2 separate parts (50.0% of the area, " + n + " triangles; 50.0%, " + n + " triangles)"),
            std::string::npos)
      << e;
  expect_no_output(out);
}

// Issue 19.5: what a user sees for a mesh with caps wound inward and a stray speck: both
// mended, each with a warning on stderr, and a template written.
TEST(TemplateCli, MendedMeshWarnsAndWritesATemplate) {
  const fs::path dir = test::scratch_dir("cli-mend");
  write_triangle_mesh(dir / "mend.ply", test::with_stray_part_first(test::with_caps_flipped(make_procedural_stick({}))));
  const fs::path out = dir / "stick";
  testing::internal::CaptureStderr();
  const std::string e = run_cli({"template", "--mesh", (dir / "mend.ply").string(), "--out", out.string()});
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(e, "");
  EXPECT_NE(err.find("stickbend: warning: mesh has 2 separate parts: kept the largest"), std::string::npos) << err;
  EXPECT_NE(err.find("stickbend: warning: mesh is not consistently oriented: turned 96 of"), std::string::npos) << err;
  EXPECT_TRUE(check_template(load_template(out)).ok);
}

TEST(TemplateCli, ImportedMeshInMillimetres) {
  const fs::path dir = test::scratch_dir("cli-mm");
  TriangleMesh mm = make_procedural_stick({});
  for (Vec3& p : mm.vertices) p *= 1000;
  write_triangle_mesh(dir / "stick_mm.obj", mm);
  const fs::path out = dir / "bundle";
  // Without --scale the size check names the likely unit mistake and the fix.
  const std::string e = run_cli({"template", "--mesh", (dir / "stick_mm.obj").string(), "--out", out.string()});
  EXPECT_NE(e.find("units long: it looks like millimetres; pass --scale 0.001"), std::string::npos) << e;
  expect_no_output(out);
  ASSERT_EQ(run_cli({"template", "--mesh", (dir / "stick_mm.obj").string(), "--scale", "0.001", "--vertices", "2000",
                     "--out", out.string()}),
            "");
  const StickTemplate t = load_template(out);
  EXPECT_NEAR(static_cast<double>(t.surface.vertices.size()), 2000, 100);
  EXPECT_TRUE(check_template(t).ok);
}

// Issue 14.1: an --out holding other files is refused before the build, and --force replaces
// only the template's own files there.
TEST(TemplateCli, OutputThatIsNoTemplateIsRefusedAndForceKeepsOtherFiles) {
  const fs::path out = test::scratch_dir("cli-guard") / "v";
  fs::create_directories(out);
  std::ofstream(out / "keep") << "x";
  const std::string e = run_cli({"template", "--procedural", "--out", out.string()});
  EXPECT_NE(e.find("--force"), std::string::npos) << e;
  EXPECT_TRUE(fs::exists(out / "keep"));
  EXPECT_FALSE(fs::exists(out / "template.json"));
  ASSERT_EQ(run_cli({"template", "--procedural", "--force", "--out", out.string()}), "");
  EXPECT_TRUE(fs::exists(out / "keep"));
  EXPECT_TRUE(check_template(load_template(out)).ok);
}

TEST(TemplateCli, NeedsASource) {
  const fs::path out = test::scratch_dir("cli-none") / "stick";
  EXPECT_NE(run_cli({"template", "--out", out.string()}).find("--procedural or --mesh"), std::string::npos);
  expect_no_output(out);
}

}  // namespace
}  // namespace sb
