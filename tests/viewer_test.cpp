// The viewer on a synthetic result written here: a procedural stick, posed in front of camera 0
// and bent by a known amount per frame.
#include <gtest/gtest.h>

#include "cli_test_support.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "runtime/context.h"
#include "runtime_gpu_test.h"
#include "stick_template/procedural.h"
#include "stick_template/tetgen_format.h"
#include "synth/ray_renderer.h"
#include "synth/synthesize.h"
#include "viewer/camera_overlay.h"
#include "viewer/live_window.h"
#include "viewer/offscreen.h"
#include "viewer/result.h"
#include "viewer/scene.h"

namespace fs = std::filesystem;
using namespace sb;
using namespace sb::viewer;

namespace {

// xvfb-run with its search for a free display starting at a number of this process's own: two
// tests starting xvfb-run -a at once both take :99, and one client then fails to open it.
std::string xvfb_run() {
  return "xvfb-run -n " + std::to_string(100 + ::getpid() % 800) + " -a -s '-screen 0 1280x800x24' ";
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / ("viewer_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TriangleMesh rest_stick() {
  StickParams p;
  p.station_spacing = 0.0075;  // the coarsest it allows: a few thousand vertices
  p.section_points = 16;
  return make_procedural_stick(p);
}

RigidPose stick_pose() {
  RigidPose pose;
  pose.rotation = Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix() *
                  Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  pose.translation = Vec3(-0.7, -0.2, 3.0);
  return pose;
}

// The shaft bent in the stick plane by `tip_m` at the butt-to-hosel length (quadratic in x),
// then posed 3 m in front of camera 0, tilted like a stick in a shot.
TriangleMesh bent_and_posed(const TriangleMesh& rest, double tip_m) {
  const RigidPose pose = stick_pose();
  TriangleMesh out = rest;
  for (Vec3& v : out.vertices) {
    const double s = std::clamp(v.x() / 1.45, 0.0, 1.2);
    v = pose.apply(v + Vec3(0, tip_m * s * s, 0));
  }
  return out;
}

// Stand-in tets over the surface vertices (4 consecutive ones each): the viewer only maps
// per-tet values onto vertices, it never needs their geometry.
std::vector<Tet> stand_in_tets(std::size_t vertex_count) {
  std::vector<Tet> tets;
  for (std::size_t i = 0; i + 3 < vertex_count; i += 4) {
    const auto v = static_cast<std::int32_t>(i);
    tets.push_back({v, v + 1, v + 2, v + 3});
  }
  return tets;
}

// Strain growing along the stick (rest x) and with the bend, per tet.
std::vector<double> strain_along(const TriangleMesh& rest, const std::vector<Tet>& tets, double scale) {
  std::vector<double> out;
  for (const Tet& t : tets) out.push_back(scale * std::clamp(rest.vertices[t[0]].x() / 1.45, 0.0, 1.0));
  return out;
}

// OUT/meshes/00000k.ply for k < frames (frame k bent by 0.08 k m), OUT/angles.csv,
// OUT/template/volume.ele with OUT/strain/00000k.csv, and OUT/curves.csv (the posed shaft axis).
fs::path write_result(const std::string& name, int frames) {
  const fs::path out = temp_dir(name);
  fs::create_directories(out / "meshes");
  fs::create_directories(out / "strain");
  fs::create_directories(out / "template");
  const TriangleMesh rest = rest_stick();
  const std::vector<Tet> tets = stand_in_tets(rest.vertices.size());
  {
    std::ofstream ele(out / "template" / "volume.ele");
    write_tetgen_tets(ele, tets);
  }
  std::ofstream angles(out / "angles.csv");
  angles << "frame,time_s,angle_ab_deg,angle_ac_deg,tip_deflection_mm\n";
  std::ofstream curves(out / "curves.csv");
  curves << "frame,s_min,s_max,c0x,c0y,c0z,c1x,c1y,c1z,c2x,c2y,c2z,c3x,c3y,c3z,knot,jx,jy,jz\n";
  const RigidPose pose = stick_pose();
  for (int k = 0; k < frames; ++k) {
    write_triangle_mesh(out / "meshes" / frame_file_name(k, ".ply"), bent_and_posed(rest, 0.08 * k));
    angles << k << "," << k / 275.0 << "," << 3.0 * k << "," << 4.0 * k << "," << 80.0 * k << "\n";
    std::ofstream strain(out / "strain" / frame_file_name(k, ".csv"));
    strain << "tet,strain\n";
    const std::vector<double> values = strain_along(rest, tets, 0.002 * k);
    for (std::size_t t = 0; t < values.size(); ++t) strain << t << "," << values[t] << "\n";
    // The straight axis x in [0, 1.2] of the rest stick, posed: c0 = pose(0), c1 = R e_x.
    const Vec3 c0 = pose.translation, c1 = pose.rotation * Vec3::UnitX();
    curves << k << ",0,1.2," << c0.x() << "," << c0.y() << "," << c0.z() << "," << c1.x() << "," << c1.y() << ","
           << c1.z() << ",0,0,0,0,0,0,0,0,0,0\n";
  }
  return out;
}

bool is_background(const cv::Vec3b& p) {
  return p[0] == kBackgroundBgr[0] && p[1] == kBackgroundBgr[1] && p[2] == kBackgroundBgr[2];
}

// The pixels the projected triangles cover, rasterized on the CPU with 8 bits of subpixel precision.
cv::Mat coverage(const TriangleMesh& mesh, const Eigen::Matrix4d& vp, int width, int height) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  constexpr int kShift = 8;
  for (const Triangle& t : mesh.triangles) {
    std::array<cv::Point, 3> corners;
    for (int c = 0; c < 3; ++c) {
      // fillConvexPoly fills pixel (i, j) when its integer corner is inside; shift by half a
      // pixel so that pixel centres are what is tested, as the rasterizer does.
      const Eigen::Vector3d p = project_to_pixel(vp, mesh.vertices[t[c]], width, height);
      corners[c] = cv::Point(static_cast<int>(std::lround((p.x() - 0.5) * (1 << kShift))),
                             static_cast<int>(std::lround((p.y() - 0.5) * (1 << kShift))));
    }
    cv::fillConvexPoly(mask, corners.data(), 3, cv::Scalar(255), cv::LINE_8, kShift);
  }
  return mask;
}

using sb::testing::CommandRun;
using sb::testing::run_stickbend;

}  // namespace

TEST(ViewerScene, RigidMotionIsNoDeflectionAndBendingIs) {
  const TriangleMesh rest = rest_stick();
  // The grip is the butt end (x = 0 in the procedural stick's frame), not the blade.
  const std::vector<std::int32_t> grip = grip_vertices(rest);
  ASSERT_GT(grip.size(), 10u);
  for (const std::int32_t i : grip) ASSERT_LT(rest.vertices[i].x(), 0.5);
  const TriangleMesh posed = bent_and_posed(rest, 0.0);
  for (const double d : deflection_from_rest(posed, rest, grip)) ASSERT_LT(d, 1e-9);
  const TriangleMesh bent = bent_and_posed(rest, 0.1);
  const std::vector<double> d = deflection_from_rest(bent, rest, grip);
  const double max = *std::max_element(d.begin(), d.end());
  // Measured from the grip: the blade end moves by about the imposed tip deflection.
  EXPECT_GT(max, 0.03);
  EXPECT_LT(max, 0.2);
}

TEST(ViewerScene, ColourMapEndsAndCameraCentre) {
  EXPECT_GT(colour_map(0)[2], colour_map(0)[0]);  // blue at rest
  EXPECT_GT(colour_map(1)[0], colour_map(1)[2]);  // red at the maximum
  EXPECT_EQ(colour_map(-1), colour_map(0));
  Bounds b;
  b.add(bent_and_posed(rest_stick(), 0));
  for (const ViewPreset v : {ViewPreset::front, ViewPreset::side, ViewPreset::orbit}) {
    const Camera c = frame_camera(b, v, 1.5);
    const Eigen::Vector3d centre = project_to_pixel(view_projection(c, 1.5), c.target, 300, 200);
    EXPECT_NEAR(centre.x(), 150, 1e-9);
    EXPECT_NEAR(centre.y(), 100, 1e-9);
    EXPECT_GT(centre.z(), 0);
  }
  EXPECT_THROW(parse_view("top"), std::invalid_argument);
}

TEST(ViewerResult, ReadsMeshesAnglesAndTheTruthFolderOfAShot) {
  const fs::path out = write_result("read", 3);
  const ResultIndex index = scan_result(out);
  EXPECT_EQ(index.frames, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(index.angles.size(), 3u);
  const auto max = angle_maximum(index.angles);
  ASSERT_TRUE(max);
  EXPECT_EQ(max->frame_ac, 2);
  EXPECT_DOUBLE_EQ(max->angle_ac_deg, 8.0);
  // A shot directory: its truth/ is read.
  const fs::path shot = temp_dir("shot");
  fs::rename(out, shot / "truth");
  EXPECT_EQ(scan_result(shot).dir, shot / "truth");
}

TEST(ViewerResult, BadInputIsAClearError) {
  const fs::path empty = temp_dir("empty");
  try {
    scan_result(empty);
    FAIL() << "no error for a directory without meshes/";
  } catch (const ResultError& e) {
    EXPECT_NE(std::string(e.what()).find("no meshes/ folder"), std::string::npos) << e.what();
  }
  fs::create_directories(empty / "meshes");
  EXPECT_THROW(scan_result(empty), ResultError);
  EXPECT_NO_THROW(scan_result(empty, /*allow_empty=*/true));

  const fs::path out = write_result("mismatch", 2);
  TriangleMesh small = rest_stick();
  small.vertices.pop_back();
  std::erase_if(small.triangles, [&](const Triangle& t) {
    return std::any_of(t.begin(), t.end(), [&](std::int32_t v) { return v >= static_cast<int>(small.vertices.size()); });
  });
  write_triangle_mesh(out / "meshes" / "000001.ply", small);
  const ResultIndex index = scan_result(out);
  const TriangleMesh rest = load_rest(index);
  try {
    load_frame(index, 1, &rest);
    FAIL() << "no error for a frame with another vertex count";
  } catch (const ResultError& e) {
    EXPECT_NE(std::string(e.what()).find("000001.ply has " + std::to_string(small.vertices.size()) + " vertices"),
              std::string::npos)
        << e.what();
  }
}

class ViewerOffscreen : public ::testing::Test {
 protected:
  void SetUp() override {
    OffscreenOptions o;
    o.validation = true;
    try {
      renderer_ = OffscreenRenderer::create(o);
    } catch (const gpu::NoDeviceError& e) {
      return gpu::testing::skip_or_fail_without_gpu(std::string("no Vulkan device with a graphics queue: ") + e.what());
    }
  }
  void TearDown() override {
    if (renderer_) {
      EXPECT_EQ(renderer_->validation_error_count(), 0u) << renderer_->validation_messages();
    }
  }
  std::unique_ptr<OffscreenRenderer> renderer_;
};

// Stick pixels exactly where the projected triangles are, background elsewhere, for each view.
TEST_F(ViewerOffscreen, StickWhereItsVerticesProjectBackgroundElsewhere) {
  const TriangleMesh rest = rest_stick();
  const TriangleMesh mesh = bent_and_posed(rest, 0.16);
  const std::vector<double> deflection = deflection_from_rest(mesh, rest, grip_vertices(rest));
  const double max = *std::max_element(deflection.begin(), deflection.end());
  Bounds bounds;
  bounds.add(mesh);
  constexpr int kW = 480, kH = 320;
  for (const ViewPreset view : {ViewPreset::front, ViewPreset::side, ViewPreset::orbit}) {
    SCOPED_TRACE(static_cast<int>(view));
    const Camera camera = frame_camera(bounds, view, double(kW) / kH);
    const cv::Mat image = renderer_->render({make_draw_mesh(mesh, deflection, max), {}, {}, {}}, camera, kW, kH);
    ASSERT_EQ(image.size(), cv::Size(kW, kH));
    ASSERT_EQ(image.type(), CV_8UC3);
    const Eigen::Matrix4d vp = view_projection(camera, double(kW) / kH);

    int vertices_inside = 0, vertices_missed = 0;
    for (const Vec3& v : mesh.vertices) {
      const Eigen::Vector3d p = project_to_pixel(vp, v, kW, kH);
      const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
      ASSERT_GT(p.z(), 0);
      // Framing keeps the whole stick in the image.
      ASSERT_TRUE(x >= 0 && x < kW && y >= 0 && y < kH) << "vertex outside the image at " << p.transpose();
      ++vertices_inside;
      // A silhouette vertex may sit just off a pixel centre: any of its 3x3 neighbours will do.
      bool stick = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, kW - 1), yy = std::clamp(y + dy, 0, kH - 1);
          stick = stick || !is_background(image.at<cv::Vec3b>(yy, xx));
        }
      vertices_missed += stick ? 0 : 1;
    }
    EXPECT_GT(vertices_inside, 1000);
    EXPECT_EQ(vertices_missed, 0);

    // Away from the silhouette (2 px either side), the image must agree with CPU coverage.
    const cv::Mat covered = coverage(mesh, vp, kW, kH);
    cv::Mat inner, outer;
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {5, 5});
    cv::erode(covered, inner, kernel);
    cv::dilate(covered, outer, kernel);
    int inner_count = 0, inner_background = 0, outside_count = 0, outside_stick = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const bool bg = is_background(image.at<cv::Vec3b>(y, x));
        if (inner.at<std::uint8_t>(y, x)) ++inner_count, inner_background += bg ? 1 : 0;
        if (!outer.at<std::uint8_t>(y, x)) ++outside_count, outside_stick += bg ? 0 : 1;
      }
    EXPECT_GT(inner_count, 300);
    EXPECT_EQ(inner_background, 0);
    EXPECT_GT(outside_count, kW * kH / 2);
    EXPECT_EQ(outside_stick, 0);
  }
}

// Colours follow deflection: all blue-ish at rest, red where the bent stick deflects most.
TEST_F(ViewerOffscreen, ColoursFollowDeflection) {
  const TriangleMesh rest = rest_stick();
  Bounds bounds;
  bounds.add(bent_and_posed(rest, 0.16));
  const Camera camera = frame_camera(bounds, ViewPreset::front, 1.5);
  const auto count_red_and_blue = [&](double tip_m, double scale_m) {
    const TriangleMesh mesh = bent_and_posed(rest, tip_m);
    const cv::Mat image =
        renderer_->render({make_draw_mesh(mesh, deflection_from_rest(mesh, rest, grip_vertices(rest)), scale_m), {}, {}, {}},
                          camera, 300, 200);
    std::pair<int, int> out{0, 0};
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) {
        const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
        if (is_background(p)) continue;
        if (p[2] > p[0] + 40) ++out.first;
        if (p[0] > p[2] + 40) ++out.second;
      }
    return out;
  };
  const auto [rest_red, rest_blue] = count_red_and_blue(0.0, 0.05);
  EXPECT_EQ(rest_red, 0);
  EXPECT_GT(rest_blue, 200);
  const auto [bent_red, bent_blue] = count_red_and_blue(0.16, 0.05);
  EXPECT_GT(bent_red, 20);
  EXPECT_GT(bent_blue, 0);
}

// The overlays: cloud points where they project, ghost edges only when asked for.
TEST_F(ViewerOffscreen, GhostAndCloudOverlaysShowWhereTheyProject) {
  const TriangleMesh rest = rest_stick();
  const TriangleMesh mesh = bent_and_posed(rest, 0.16);
  LoadedFrame frame;
  frame.mesh = mesh;
  frame.rest_fitted = rest_fitted_to(mesh, rest, grip_vertices(rest));
  frame.deflection = deflection_from_rest(mesh, rest, grip_vertices(rest));
  // Points 0.3 m nearer camera 0 than stick vertices, so nothing hides them, and beside the stick.
  PointCloud cloud;
  for (std::size_t i = 0; i < mesh.vertices.size(); i += mesh.vertices.size() / 40) {
    cloud.points.push_back(mesh.vertices[i] + Vec3(0, 0.12, -0.3));
  }
  frame.cloud = cloud;
  Bounds bounds;
  bounds.add(mesh);
  for (const Vec3& p : cloud.points) bounds.min = bounds.min.cwiseMin(p), bounds.max = bounds.max.cwiseMax(p);
  constexpr int kW = 400, kH = 300;
  const Camera camera = frame_camera(bounds, ViewPreset::front, double(kW) / kH);
  const Eigen::Matrix4d vp = view_projection(camera, double(kW) / kH);
  const auto count = [](const cv::Mat& image, const cv::Vec3b& colour) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) n += image.at<cv::Vec3b>(y, x) == colour ? 1 : 0;
    return n;
  };
  const auto bgr = [](const std::array<float, 3>& c) {
    return cv::Vec3b(static_cast<std::uint8_t>(std::lround(c[2] * 255)), static_cast<std::uint8_t>(std::lround(c[1] * 255)),
                     static_cast<std::uint8_t>(std::lround(c[0] * 255)));
  };
  const cv::Vec3b cloud_colour = bgr(make_cloud_points(cloud).vertices[0].colour);
  const cv::Vec3b ghost_colour = bgr(make_ghost_lines(frame.rest_fitted, mesh.triangles).vertices[0].colour);

  SceneOptions options;
  options.max_deflection = 0.1;
  const cv::Mat plain = renderer_->render(make_scene(frame, options), camera, kW, kH);
  EXPECT_EQ(count(plain, cloud_colour), 0);
  EXPECT_EQ(count(plain, ghost_colour), 0);

  options.ghost = options.cloud = true;
  const cv::Mat with = renderer_->render(make_scene(frame, options), camera, kW, kH);
  int found = 0;
  for (const Vec3& p : cloud.points) {
    const Eigen::Vector3d px = project_to_pixel(vp, p, kW, kH);
    bool hit = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = std::clamp(static_cast<int>(px.x()) + dx, 0, kW - 1), y = std::clamp(static_cast<int>(px.y()) + dy, 0, kH - 1);
        hit = hit || with.at<cv::Vec3b>(y, x) == cloud_colour;
      }
    found += hit ? 1 : 0;
  }
  EXPECT_EQ(found, static_cast<int>(cloud.points.size()));
  // The blade end has moved 0.16 m from the fitted rest shape: its ghost lies off the mesh.
  EXPECT_GT(count(with, ghost_colour), 100);
}

TEST(ViewerScene, StrainPerVertexIsTheLargestOfItsTetsAndBadFilesAreNamed) {
  const std::vector<Tet> tets = {{0, 1, 2, 3}, {2, 3, 4, 5}, {0, 1, 2, 9}};
  const std::vector<double> v = strain_per_vertex(tets, {0.001, 0.004, 0.007}, 6);  // tet 2 is out of range
  EXPECT_EQ(v, (std::vector<double>{0.001, 0.001, 0.004, 0.004, 0.004, 0.004}));

  const fs::path dir = temp_dir("strain_files");
  std::ofstream(dir / "good.csv") << "tet,strain\n0,0.5\n1,0.25\n";
  EXPECT_EQ(read_tet_strain(dir / "good.csv", 2), (std::vector<double>{0.5, 0.25}));
  try {
    read_tet_strain(dir / "good.csv", 3);
    ADD_FAILURE() << "a row count other than the tet count must fail";
  } catch (const ResultError& e) {
    EXPECT_NE(std::string(e.what()).find("good.csv has 2 rows but template/volume.ele has 3 tets"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "bad.csv") << "tet,strain\n0,0.5\n5,x\n";
  EXPECT_THROW(read_tet_strain(dir / "bad.csv", 2), ResultError);
  EXPECT_THROW(read_tet_strain(dir / "absent.csv", 2), ResultError);
}

TEST(ViewerResult, LoadsStrainAndTheCurveOfEachFrame) {
  const fs::path out = write_result("strain_curve", 3);
  ResultCache cache;
  refresh(out, cache);
  ASSERT_TRUE(cache.error.empty()) << cache.error;
  EXPECT_EQ(cache.tets.size(), stand_in_tets(rest_stick().vertices.size()).size());
  ASSERT_NE(cache.at(2), nullptr);
  EXPECT_NEAR(cache.at(2)->max_strain, 0.004, 1e-9);
  EXPECT_NEAR(cache.max_strain, 0.004, 1e-9);
  ASSERT_TRUE(cache.at(1)->curve.has_value());
  EXPECT_EQ(cache.at(1)->curve->frame, 1);
  EXPECT_NEAR((cache.at(1)->curve->axis.at(0.0) - stick_pose().translation).norm(), 0, 1e-9);
  EXPECT_EQ(cache.index.curves.size(), 3u);
}

// Strain colours: red where the strain is high, blue where it is low, on the same mesh whose
// deflection colouring is uniform.
TEST_F(ViewerOffscreen, StrainColoursDifferWhereStrainDiffers) {
  const TriangleMesh rest = rest_stick();
  LoadedFrame frame;
  frame.mesh = bent_and_posed(rest, 0.0);
  frame.deflection.assign(frame.mesh.vertices.size(), 0.0);
  frame.strain.resize(frame.mesh.vertices.size());
  for (std::size_t i = 0; i < rest.vertices.size(); ++i) frame.strain[i] = rest.vertices[i].x() > 0.8 ? 0.003 : 0.0;
  Bounds bounds;
  bounds.add(frame.mesh);
  constexpr int kW = 360, kH = 240;
  const Camera camera = frame_camera(bounds, ViewPreset::front, double(kW) / kH);
  const Eigen::Matrix4d vp = view_projection(camera, double(kW) / kH);
  SceneOptions options;
  options.colour = ColourBy::strain;
  options.max_strain = 0.003;
  options.max_deflection = 0.05;
  const cv::Mat image = renderer_->render(make_scene(frame, options), camera, kW, kH);
  // Each vertex's pixel (3x3, for silhouette vertices) is red on the strained part, blue elsewhere.
  int high_red = 0, high = 0, low_blue = 0, low = 0;
  for (std::size_t i = 0; i < rest.vertices.size(); ++i) {
    const double x = rest.vertices[i].x();
    if (std::abs(x - 0.8) < 0.05) continue;  // the colour ramps across the edge triangles
    const Eigen::Vector3d p = project_to_pixel(vp, frame.mesh.vertices[i], kW, kH);
    bool red = false, blue = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Vec3b c = image.at<cv::Vec3b>(std::clamp(int(p.y()) + dy, 0, kH - 1), std::clamp(int(p.x()) + dx, 0, kW - 1));
        if (is_background(c)) continue;
        red = red || c[2] > c[0] + 40;
        blue = blue || c[0] > c[2] + 40;
      }
    if (x > 0.8) ++high, high_red += red ? 1 : 0;
    else ++low, low_blue += blue ? 1 : 0;
  }
  ASSERT_GT(high, 100);
  ASSERT_GT(low, 100);
  EXPECT_GT(high_red, high * 95 / 100);
  EXPECT_GT(low_blue, low * 95 / 100);
  // The same frame coloured by deflection (zero everywhere) has no red at all.
  options.colour = ColourBy::deflection;
  const cv::Mat by_deflection = renderer_->render(make_scene(frame, options), camera, kW, kH);
  int red_pixels = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const cv::Vec3b c = by_deflection.at<cv::Vec3b>(y, x);
      red_pixels += !is_background(c) && c[2] > c[0] + 40 ? 1 : 0;
    }
  EXPECT_EQ(red_pixels, 0);
  // Asked for strain without any: one grey, neither red nor blue.
  frame.strain.clear();
  options.colour = ColourBy::strain;
  const DrawScene grey = make_scene(frame, options);
  EXPECT_EQ(grey.mesh.vertices.front().colour, grey.mesh.vertices.back().colour);
  EXPECT_EQ(grey.mesh.vertices.front().colour[0], grey.mesh.vertices.front().colour[2]);
}

// The fitted curve: its colour where its sample points project, and nowhere when it is off.
TEST_F(ViewerOffscreen, CurvePixelsLandWhereItsPointsProject) {
  const TriangleMesh rest = rest_stick();
  LoadedFrame frame;
  frame.mesh = bent_and_posed(rest, 0.0);
  frame.deflection.assign(frame.mesh.vertices.size(), 0.0);
  // The straight shaft's axis (the centre of its sections), inside the mesh as a real fit is:
  // the overlay must show through the mesh.
  Vec3 centre = Vec3::Zero();
  int in_section = 0;
  for (const Vec3& v : rest.vertices) {
    if (std::abs(v.x() - 0.5) < 0.05) centre += v, ++in_section;
  }
  ASSERT_GT(in_section, 8);
  centre /= in_section;
  FittedCurve curve;
  curve.frame = 0;
  curve.axis.s_min = 0.1;
  curve.axis.s_max = 1.1;
  curve.axis.c = {stick_pose().apply(Vec3(0, centre.y(), centre.z())), stick_pose().rotation * Vec3::UnitX(), Vec3::Zero(),
             Vec3::Zero()};
  frame.curve = curve;
  Bounds bounds;
  bounds.add(frame.mesh);
  for (const DrawVertex& v : make_curve_lines(curve).vertices) {
    const Vec3 p(v.position[0], v.position[1], v.position[2]);
    bounds.min = bounds.min.cwiseMin(p), bounds.max = bounds.max.cwiseMax(p);
  }
  constexpr int kW = 400, kH = 300;
  const Camera camera = frame_camera(bounds, ViewPreset::front, double(kW) / kH);
  const Eigen::Matrix4d vp = view_projection(camera, double(kW) / kH);
  const std::array<float, 3> c = make_curve_lines(curve).vertices[0].colour;
  const cv::Vec3b colour(static_cast<std::uint8_t>(std::lround(c[2] * 255)), static_cast<std::uint8_t>(std::lround(c[1] * 255)),
                         static_cast<std::uint8_t>(std::lround(c[0] * 255)));
  const auto count = [&](const cv::Mat& image) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) n += image.at<cv::Vec3b>(y, x) == colour ? 1 : 0;
    return n;
  };
  SceneOptions options;
  options.max_deflection = 0.1;
  EXPECT_EQ(count(renderer_->render(make_scene(frame, options), camera, kW, kH)), 0);
  options.curve = true;
  const cv::Mat with = renderer_->render(make_scene(frame, options), camera, kW, kH);
  int found = 0, samples = 0;
  for (int i = 0; i <= 20; ++i) {
    const double s = curve.axis.s_min + (curve.axis.s_max - curve.axis.s_min) * i / 20.0;
    const Eigen::Vector3d px = project_to_pixel(vp, curve.axis.at(s), kW, kH);
    ++samples;
    bool hit = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        hit = hit || with.at<cv::Vec3b>(std::clamp(int(px.y()) + dy, 0, kH - 1), std::clamp(int(px.x()) + dx, 0, kW - 1)) == colour;
      }
    found += hit ? 1 : 0;
    EXPECT_TRUE(hit) << "no curve pixel near s = " << s << " at " << px.transpose();
  }
  EXPECT_EQ(found, samples);
  // A line about as long as the curve's projection, one pixel wide: no more curve pixels than that.
  const Eigen::Vector3d a = project_to_pixel(vp, curve.axis.at(curve.axis.s_min), kW, kH);
  const Eigen::Vector3d b = project_to_pixel(vp, curve.axis.at(curve.axis.s_max), kW, kH);
  const double length = (a - b).head<2>().norm();
  EXPECT_GT(count(with), length * 0.8);
  EXPECT_LT(count(with), length * 3);
}

// The mesh projected onto a synthetic shot's camera images: the overlay covers the pixels where
// the synthetic renderer saw the stick (its label image), and stays off the others.
TEST(ViewerCameraOverlay, ProjectedMeshLandsOnStickPixels) {
  const fs::path shot_dir = temp_dir("overlay") / "shot";
  const CommandRun synth = run_stickbend("synth --preset slapshot --frames 1 --out " + shot_dir.string());
  ASSERT_EQ(synth.exit_code, 0) << synth.output;
  const Shot shot = open_shot(shot_dir);
  const TriangleMesh mesh = read_triangle_mesh(shot_dir / "truth" / "meshes" / "000000.ply");
  const StereoPair pair = read_stereo_pair(shot, 0);
  std::vector<double> zero(mesh.vertices.size(), 0.0);
  const DrawMesh colours = make_draw_mesh(mesh, zero, 1.0);
  synth::RayRenderer labeller;
  const std::array<synth::RenderMesh, 1> meshes = {synth::RenderMesh{&mesh, nullptr, {}, 1}};
  labeller.set_scene(meshes);
  for (int camera = 0; camera < 2; ++camera) {
    SCOPED_TRACE(camera);
    const cv::Mat& image = camera == 0 ? pair.left : pair.right;
    const cv::Mat overlay = overlay_mesh(image, colours, shot.calibration, camera);
    ASSERT_EQ(overlay.size(), image.size());
    ASSERT_EQ(overlay.type(), CV_8UC3);
    cv::Mat original;
    cv::cvtColor(image, original, cv::COLOR_GRAY2BGR);
    cv::Mat changed_any = cv::Mat::zeros(image.size(), CV_8U);
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) changed_any.at<std::uint8_t>(y, x) = overlay.at<cv::Vec3b>(y, x) != original.at<cv::Vec3b>(y, x) ? 255 : 0;

    synth::PinholeCamera pinhole;
    pinhole.K = camera == 0 ? shot.calibration.K0 : shot.calibration.K1;
    if (camera == 1) {
      pinhole.world_to_camera.rotation = shot.calibration.R;
      pinhole.world_to_camera.translation = shot.calibration.T;
    }
    pinhole.width = image.cols;
    pinhole.height = image.rows;
    synth::RenderOptions ro;
    ro.samples_per_pixel = 1;
    const cv::Mat labels = labeller.render(pinhole, ro).labels;
    cv::Mat stick = labels > 0, inner, outer;
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
    cv::erode(stick, inner, kernel);
    cv::dilate(stick, outer, kernel);
    const int stick_pixels = cv::countNonZero(stick);
    ASSERT_GT(stick_pixels, 2000);
    // Every stick pixel away from the silhouette is overlaid; nothing a pixel beyond it is.
    int inner_missed = 0, outside_hit = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) {
        const bool hit = changed_any.at<std::uint8_t>(y, x) != 0;
        if (inner.at<std::uint8_t>(y, x) && !hit) ++inner_missed;
        if (!outer.at<std::uint8_t>(y, x) && hit) ++outside_hit;
      }
    EXPECT_LT(inner_missed, cv::countNonZero(inner) / 100) << "stick pixels without the overlay";
    EXPECT_LT(outside_hit, stick_pixels / 100) << "overlay off the stick";
    EXPECT_GT(cv::countNonZero(changed_any), stick_pixels * 8 / 10);
  }

  // The window shows the same overlay on its camera images (colour_map's blue on grey).
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) return;
  if (gpu::list_devices().empty()) return gpu::testing::skip_or_fail_without_gpu("no Vulkan device for the window");
  const fs::path png = shot_dir.parent_path() / "view.png";
  const CommandRun view = run_stickbend("view " + shot_dir.string() + " --size 1024x640 --frames 3 --screenshot " +
                                            png.string(),
                                        "STICKBEND_VALIDATION=1 " + xvfb_run());
  ASSERT_EQ(view.exit_code, 0) << view.output;
  const cv::Mat screen = cv::imread(png.string());
  ASSERT_EQ(screen.size(), cv::Size(1024, 640));
  // The Cameras panel: below the 3D view, right of the Result panel, under its title bar.
  int tinted = 0;
  for (int y = 450; y < 625; ++y)
    for (int x = 450; x < 1010; ++x) {
      const cv::Vec3b p = screen.at<cv::Vec3b>(y, x);
      tinted += p[0] > p[2] + 60 && p[1] > p[2] ? 1 : 0;
    }
  EXPECT_GT(tinted, 300) << "no mesh drawn over the camera images";
}

TEST(ViewerRenderCommand, WritesEveryFrameAndFailsClearlyOnBadInput) {
  if (gpu::list_devices().empty()) return gpu::testing::skip_or_fail_without_gpu("no Vulkan device");
  const fs::path out = write_result("cli", 3);
  const fs::path frames = temp_dir("cli_frames");
  const CommandRun all = run_stickbend("render " + out.string() + " --all --out " + frames.string() +
                                       " --size 320x200 --view orbit");
  ASSERT_EQ(all.exit_code, 0) << all.output;
  for (const char* name : {"000000.png", "000001.png", "000002.png"}) {
    const cv::Mat png = cv::imread((frames / name).string());
    ASSERT_FALSE(png.empty()) << name << "\n" << all.output;
    EXPECT_EQ(png.size(), cv::Size(320, 200));
  }
  // Frames of an earlier, longer render go, or the folder would read as one render of both; a
  // folder holding other files is not the render's to clear.
  fs::copy_file(frames / "000002.png", frames / "000005.png");
  const CommandRun again = run_stickbend("render " + out.string() + " --all --no-mp4 --out " + frames.string() +
                                         " --size 320x200");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("replacing an earlier render"), std::string::npos) << again.output;
  EXPECT_FALSE(fs::exists(frames / "000005.png"));
  EXPECT_TRUE(fs::exists(frames / "000002.png"));
  const fs::path foreign = temp_dir("cli_foreign");
  std::ofstream(foreign / "notes.txt") << "mine\n";
  const CommandRun refused = run_stickbend("render " + out.string() + " --all --out " + foreign.string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("holds files no render writes (notes.txt)"), std::string::npos) << refused.output;
  EXPECT_TRUE(fs::exists(foreign / "notes.txt"));
  // An interrupted run is drawn as far as it went, with a word.
  std::ofstream(out / "report.json") << R"({"format": "stickbend-result", "complete": false, "frames": []})";
  const CommandRun unfinished = run_stickbend("render " + out.string() + " --frame 2 --size 320x200 --out " +
                                              (frames / "unfinished.png").string());
  EXPECT_EQ(unfinished.exit_code, 0) << unfinished.output;
  EXPECT_NE(unfinished.output.find("did not finish (report.json \"complete\": false): it holds 3 frames' meshes"), std::string::npos)
      << unfinished.output;
  fs::remove(out / "report.json");
  const fs::path one = frames / "one.png";
  const CommandRun single = run_stickbend("render " + out.string() + " --frame 2 --ghost --cloud --out " + one.string());
  ASSERT_EQ(single.exit_code, 0) << single.output;
  EXPECT_EQ(cv::imread(one.string()).size(), cv::Size(1280, 720));

  const fs::path strain_png = frames / "strain.png";
  const CommandRun strain = run_stickbend("render " + out.string() + " --frame 2 --colour strain --curve --size 320x200 --out " +
                                          strain_png.string());
  ASSERT_EQ(strain.exit_code, 0) << strain.output;
  EXPECT_EQ(cv::imread(strain_png.string()).size(), cv::Size(320, 200));
  const CommandRun bad_colour = run_stickbend("render " + out.string() + " --frame 2 --colour bend --out " + one.string());
  EXPECT_NE(bad_colour.exit_code, 0);
  EXPECT_NE(bad_colour.output.find("--colour"), std::string::npos) << bad_colour.output;
  fs::remove(out / "strain" / "000001.csv");
  const CommandRun no_strain = run_stickbend("render " + out.string() + " --all --colour strain --out " + frames.string());
  EXPECT_NE(no_strain.exit_code, 0);
  EXPECT_NE(no_strain.output.find("000001.csv: missing"), std::string::npos) << no_strain.output;
  fs::remove(out / "template" / "volume.ele");
  const CommandRun no_tets = run_stickbend("render " + out.string() + " --frame 2 --colour strain --out " + one.string());
  EXPECT_NE(no_tets.exit_code, 0);
  EXPECT_NE(no_tets.output.find("no template/volume.ele"), std::string::npos) << no_tets.output;

  const CommandRun absent = run_stickbend("render " + out.string() + " --frame 7 --out " + one.string());
  EXPECT_NE(absent.exit_code, 0);
  EXPECT_NE(absent.output.find("frame 7 has no mesh"), std::string::npos) << absent.output;

  const CommandRun no_meshes = run_stickbend("render " + temp_dir("cli_empty").string() + " --all --out " +
                                             frames.string());
  EXPECT_NE(no_meshes.exit_code, 0);
  EXPECT_NE(no_meshes.output.find("no meshes/ folder"), std::string::npos) << no_meshes.output;

  // Issue 14.12: a JPEG name for PNG bytes, and a damaged cloud asked for by --cloud.
  const CommandRun jpeg = run_stickbend("render " + out.string() + " --frame 2 --out " + (frames / "x.jpg").string());
  EXPECT_NE(jpeg.exit_code, 0);
  EXPECT_NE(jpeg.output.find("name the file .png"), std::string::npos) << jpeg.output;
  EXPECT_FALSE(fs::exists(frames / "x.jpg"));
  fs::create_directories(out / "clouds");
  std::ofstream(out / "clouds" / "000002.ply", std::ios::trunc) << "ply\nformat ascii 1.0\nelement vertex 5\n";
  const CommandRun damaged_cloud =
      run_stickbend("render " + out.string() + " --frame 2 --cloud --size 320x200 --out " + one.string());
  EXPECT_NE(damaged_cloud.exit_code, 0);
  EXPECT_NE(damaged_cloud.output.find("000002.ply"), std::string::npos) << damaged_cloud.output;
  EXPECT_NE(damaged_cloud.output.find("--cloud"), std::string::npos) << damaged_cloud.output;
  EXPECT_EQ(run_stickbend("render " + out.string() + " --frame 2 --size 320x200 --out " + one.string()).exit_code, 0)
      << "without --cloud the damaged cloud is not read";

  TriangleMesh other = rest_stick();
  other.vertices.push_back(Vec3::Zero());
  write_triangle_mesh(out / "meshes" / "000002.ply", other);
  const CommandRun mismatch = run_stickbend("render " + out.string() + " --all --out " + frames.string());
  EXPECT_NE(mismatch.exit_code, 0);
  EXPECT_NE(mismatch.output.find("000002.ply has " + std::to_string(other.vertices.size()) + " vertices"),
            std::string::npos)
      << mismatch.output;
}

// What --follow relies on: frames that land later are picked up, loaded once, and a bad one is
// reported without stopping the others.
TEST(ViewerResult, RefreshPicksUpNewFramesAndKeepsGoingPastABadOne) {
  const fs::path source = write_result("follow_source", 3);
  const fs::path out = temp_dir("follow");
  fs::create_directories(out / "meshes");
  ResultCache cache;
  refresh(out, cache);
  EXPECT_NE(cache.error.find("no frame meshes yet"), std::string::npos) << cache.error;
  EXPECT_TRUE(cache.frames.empty());

  fs::copy_file(source / "meshes" / "000000.ply", out / "meshes" / "000000.ply");
  refresh(out, cache);
  EXPECT_TRUE(cache.error.empty()) << cache.error;
  ASSERT_NE(cache.at(0), nullptr);
  EXPECT_LT(cache.max_deflection, 1e-9);  // frame 0 is the rest shape

  // Frame 2 lands before frame 1, and frame 1 is damaged (another vertex count).
  fs::copy_file(source / "meshes" / "000002.ply", out / "meshes" / "000002.ply");
  TriangleMesh other = rest_stick();
  other.vertices.push_back(Vec3::Zero());
  write_triangle_mesh(out / "meshes" / "000001.ply", other);
  refresh(out, cache);
  ASSERT_EQ(cache.index.frames, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(cache.at(1), nullptr);
  EXPECT_NE(cache.error_at(1).find("vertices"), std::string::npos) << cache.error_at(1);
  ASSERT_NE(cache.at(2), nullptr);
  EXPECT_EQ(cache.at(2)->frame, 2);
  EXPECT_GT(cache.max_deflection, 0.05);
}

// The real window under Xvfb: a few frames through the swapchain, then a screenshot that shows
// the stick and the panels.
TEST(ViewerWindow, DrawsUnderXvfbAndSavesAScreenshotThatIsNotBlank) {
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "xvfb-run is missing (Debian: apt install xvfb xauth, or scripts/install-deps.sh)";
  }
  if (gpu::list_devices().empty()) return gpu::testing::skip_or_fail_without_gpu("no Vulkan device");
  const fs::path out = write_result("window", 3);
  const fs::path png = out / "screenshot.png";
  const CommandRun r = run_stickbend("view " + out.string() + " --frame 2 --size 1024x640 --frames 4 --screenshot " +
                                         png.string(),
                                     "STICKBEND_VALIDATION=1 " + xvfb_run());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty()) << r.output;
  EXPECT_EQ(image.size(), cv::Size(1024, 640));
  // The 3D view: right of the Result panel (at most 40% of the width) and below the help panel.
  const cv::Rect view(440, 200, image.cols - 440, image.rows - 200);
  int background = 0, saturated = 0;
  for (int y = view.y; y < view.y + view.height; ++y)
    for (int x = view.x; x < view.x + view.width; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      background += is_background(p) ? 1 : 0;
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      saturated += hi - lo > 80 ? 1 : 0;  // the colour-mapped stick, not grey panels
    }
  EXPECT_GT(background, view.area() / 2) << "no 3D view background";
  EXPECT_GT(saturated, 500) << "no coloured stick in the 3D view";
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  EXPECT_GT(stddev[0], 5.0) << "a flat image";
}

TEST(ViewerWindow, WithoutADisplayTheErrorPointsToRender) {
  const fs::path out = write_result("no_display", 1);
  const CommandRun headless = run_stickbend("view " + out.string() + " --frames 1", "env -u DISPLAY -u WAYLAND_DISPLAY ");
  EXPECT_NE(headless.exit_code, 0) << headless.output;
  EXPECT_NE(headless.output.find("stickbend render"), std::string::npos) << headless.output;
}

// The live window on made-up snapshots of the live loop, as `stickbend live` will run it: the
// child half of ViewerLiveWindow.DrawsTheArmedCamerasAndTheProcessedShotUnderXvfb, which runs
// this binary again under xvfb-run with STICKBEND_LIVE_WINDOW_CHILD=DIR (disabled on its own).
// Writes DIR/armed.png and DIR/processing.png; fails on validation errors.
namespace {

std::vector<LiveShotRow> made_up_session(bool processing) {
  std::vector<LiveShotRow> rows;
  rows.push_back({1, "14:02:11", "done", 60, 11.42, 14.87, 21, 1.84});
  rows.push_back({2, "14:03:40", "failed: no stick found in frame 0", 60, 0, 0, -1, -1});
  if (processing) rows.push_back({3, "14:05:02", "processing 30/60", 30, 12.30, 15.10, 20, -1});
  return rows;
}

cv::Mat made_up_camera(bool colour) {
  cv::Mat image(480, 640, CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(40 + (x + y) / 12);
  cv::line(image, {80, 420}, {560, 90}, cv::Scalar(235), 14);  // the stick
  if (!colour) return image;
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace

TEST(ViewerLiveWindow, DISABLED_Child) {
  const char* dir_env = std::getenv("STICKBEND_LIVE_WINDOW_CHILD");
  ASSERT_NE(dir_env, nullptr) << "run by ViewerLiveWindow.DrawsTheArmedCamerasAndTheProcessedShotUnderXvfb";
  const fs::path dir(dir_env);
  const TriangleMesh rest = rest_stick();

  LiveSnapshot armed;
  armed.version = 1;
  armed.status = "armed: waiting for motion (T to trigger)";
  armed.armed = true;
  armed.left = made_up_camera(false);
  armed.right = made_up_camera(true);
  armed.session = made_up_session(false);

  LiveSnapshot processing = armed;
  processing.version = 2;
  processing.status = "processing shot 0003: frame 29 of 60";
  processing.armed = false;
  processing.triangles = rest.triangles;
  processing.rest_positions = rest.vertices;
  processing.positions = bent_and_posed(rest, 0.12).vertices;
  processing.frame = 29;
  for (int k = 0; k < 30; ++k) {
    const double s = std::sin(std::numbers::pi * k / 40.0);
    processing.angles.push_back({k, k != 7, 12.3 * s, 15.1 * s});  // frame 7 not measured
  }
  processing.peak = processing.angles[20];
  processing.session = made_up_session(true);

  // While processing, each display frame gets the next frame, the stick moved 8 cm further
  // along camera 0's x: the camera has to follow it.
  int calls = 0;
  const auto moving = [&processing, &calls] {
    LiveSnapshot snap = processing;
    snap.version += static_cast<std::uint64_t>(calls);
    snap.frame = 24 + calls;
    for (Vec3& p : snap.positions) p.x() += 0.08 * calls;
    ++calls;
    return snap;
  };
  std::vector<LiveCommand> commands;
  const std::array<std::pair<std::function<LiveSnapshot()>, const char*>, 2> runs = {
      {{[&armed] { return armed; }, "armed.png"}, {moving, "processing.png"}}};
  for (const auto& [snapshot, name] : runs) {
    LiveWindowOptions options;
    options.screenshot = dir / name;
    int seen = 0;  // a few frames in; processing: at its frame 29, the stick 40 cm from where it began
    options.screenshot_when = [&seen](const LiveSnapshot& snap) { return ++seen >= 3 && (snap.armed || snap.frame == 29); };
    std::ostringstream log;
    const LiveWindowReport report = run_live_window(
        options, snapshot, [&commands](LiveCommand c) { commands.push_back(c); }, [] { return true; }, log);
    EXPECT_GE(report.frames_drawn, 3) << name;
    EXPECT_EQ(report.validation_errors, 0u) << report.validation_messages;
    EXPECT_NE(log.str().find(name), std::string::npos) << log.str();
  }
  // keep_open ends the loop: two frames, no screenshot.
  LiveWindowOptions options;
  options.screenshot = dir / "never.png";
  options.screenshot_when = [](const LiveSnapshot&) { return false; };
  int asked = 0;
  std::ostringstream log;
  const LiveWindowReport report = run_live_window(
      options, [&processing] { return processing; }, [&commands](LiveCommand c) { commands.push_back(c); },
      [&asked] { return ++asked <= 2; }, log);
  EXPECT_LE(report.frames_drawn, 2);
  EXPECT_EQ(report.validation_errors, 0u) << report.validation_messages;
  EXPECT_FALSE(fs::exists(dir / "never.png"));
  EXPECT_TRUE(commands.empty()) << "no keys were pressed";
}

TEST(ViewerLiveWindow, DrawsTheArmedCamerasAndTheProcessedShotUnderXvfb) {
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "xvfb-run is missing (Debian: apt install xvfb xauth, or scripts/install-deps.sh)";
  }
  if (gpu::list_devices().empty()) return gpu::testing::skip_or_fail_without_gpu("no Vulkan device");
  const fs::path dir = temp_dir("live_window");
  const fs::path self = fs::read_symlink("/proc/self/exe");
  const CommandRun r = sb::testing::run_command(
      "STICKBEND_VALIDATION=1 STICKBEND_LIVE_WINDOW_CHILD=" + dir.string() + " " + xvfb_run() +
      self.string() + " --gtest_also_run_disabled_tests --gtest_filter=ViewerLiveWindow.DISABLED_Child");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat armed = cv::imread((dir / "armed.png").string());
  const cv::Mat processing = cv::imread((dir / "processing.png").string());
  ASSERT_FALSE(armed.empty()) << r.output;
  ASSERT_FALSE(processing.empty()) << r.output;
  EXPECT_EQ(armed.size(), cv::Size(1280, 800));
  EXPECT_EQ(processing.size(), cv::Size(1280, 800));
  for (const cv::Mat* image : {&armed, &processing}) {
    cv::Mat grey;
    cv::cvtColor(*image, grey, cv::COLOR_BGR2GRAY);
    cv::Scalar mean, stddev;
    cv::meanStdDev(grey, mean, stddev);
    EXPECT_GT(stddev[0], 5.0) << "a flat image";
  }
  // Armed: the cameras' bright stick line fills the middle. Processing: the colour-mapped
  // stick in the 3D view right of the Shot panel (at most 42% of the width).
  const auto count = [](const cv::Mat& image, cv::Rect area, auto&& test) {
    int n = 0;
    for (int y = area.y; y < area.y + area.height; ++y)
      for (int x = area.x; x < area.x + area.width; ++x) n += test(image.at<cv::Vec3b>(y, x)) ? 1 : 0;
    return n;
  };
  const cv::Rect middle(20, 60, 1240, 480);
  const auto bright = [](const cv::Vec3b& p) { return p[0] > 220 && p[1] > 220 && p[2] > 220; };
  const auto saturated = [](const cv::Vec3b& p) {
    return std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 80;
  };
  EXPECT_GT(count(armed, middle, bright), 5000) << "no camera images while armed";
  EXPECT_GT(count(processing, cv::Rect(560, 60, 700, 480), saturated), 500) << "no coloured stick in the 3D view";
  cv::Mat difference;
  cv::absdiff(armed, processing, difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(difference > 30), armed.total() / 10) << "the armed and processing windows look alike";
}

namespace sb::viewer {
namespace {

// `stickbend live --replay` with its window under Xvfb: a synthetic shot armed, triggered by
// its motion, processed, and the window's screenshot once it is done: the peak frame's stick
// in colour in the 3D view, the session table's row done.
TEST(LiveWindowCommand, ReplayedShotIsShownUnderXvfbUntilItsPeak) {
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "xvfb-run is missing (Debian: apt install xvfb xauth, or scripts/install-deps.sh)";
  }
  if (gpu::list_devices().empty()) return gpu::testing::skip_or_fail_without_gpu("no Vulkan device");
  const fs::path dir = temp_dir("live_replay");
  synth::SynthOptions o;
  o.frames = 10;
  o.peak_frame = 16;
  o.seed = 7;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, dir / "shot");
  const fs::path png = dir / "live.png";
  const sb::testing::CommandRun r =
      sb::testing::run_stickbend("live --replay " + (dir / "shot").string() + " --out " + (dir / "session").string() +
                                     " --replay-lead 0.1 --size 1024x640 --screenshot " + png.string(),
                                 "timeout 100 env STICKBEND_VALIDATION=1 " + xvfb_run());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"event\":\"done\""), std::string::npos) << r.output;
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty()) << r.output;
  EXPECT_EQ(image.size(), cv::Size(1024, 640));
  // The 3D view: right of the Shot panel (at most 42% of the width), above the session table.
  const cv::Rect view(450, 60, image.cols - 460, 380);
  int saturated = 0;
  for (int y = view.y; y < view.y + view.height; ++y)
    for (int x = view.x; x < view.x + view.width; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      saturated += std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 80 ? 1 : 0;
    }
  EXPECT_GT(saturated, 300) << "no coloured stick in the 3D view";
  std::ifstream table(dir / "session" / "session.csv");
  std::string header, row;
  std::getline(table, header);
  std::getline(table, row);
  EXPECT_NE(row.find(",done,"), std::string::npos) << row;
}

}  // namespace
}  // namespace sb::viewer
