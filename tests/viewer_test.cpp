// The viewer on a synthetic result written here: a procedural stick, posed in front of camera 0
// and bent by a known amount per frame.
#include <gtest/gtest.h>

#include "cli_test_support.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include "geometry/mesh_io.h"
#include "runtime/context.h"
#include "stick_template/procedural.h"
#include "viewer/offscreen.h"
#include "viewer/result.h"
#include "viewer/scene.h"

namespace fs = std::filesystem;
using namespace sb;
using namespace sb::viewer;

namespace {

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

// The shaft bent in the stick plane by `tip_m` at the butt-to-hosel length (quadratic in x),
// then posed 3 m in front of camera 0, tilted like a stick in a shot.
TriangleMesh bent_and_posed(const TriangleMesh& rest, double tip_m) {
  RigidPose pose;
  pose.rotation = Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix() *
                  Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  pose.translation = Vec3(-0.7, -0.2, 3.0);
  TriangleMesh out = rest;
  for (Vec3& v : out.vertices) {
    const double s = std::clamp(v.x() / 1.45, 0.0, 1.2);
    v = pose.apply(v + Vec3(0, tip_m * s * s, 0));
  }
  return out;
}

// OUT/meshes/00000k.ply for k < frames (frame k bent by 0.08 k m) and OUT/angles.csv.
fs::path write_result(const std::string& name, int frames) {
  const fs::path out = temp_dir(name);
  fs::create_directories(out / "meshes");
  const TriangleMesh rest = rest_stick();
  std::ofstream angles(out / "angles.csv");
  angles << "frame,time_s,angle_ab_deg,angle_ac_deg,tip_deflection_mm\n";
  for (int k = 0; k < frames; ++k) {
    char file[16];
    std::snprintf(file, sizeof file, "%06d.ply", k);
    write_triangle_mesh(out / "meshes" / file, bent_and_posed(rest, 0.08 * k));
    angles << k << "," << k / 275.0 << "," << 3.0 * k << "," << 4.0 * k << "," << 80.0 * k << "\n";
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
      GTEST_SKIP() << "no Vulkan device with a graphics queue: " << e.what();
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
    const cv::Mat image = renderer_->render({make_draw_mesh(mesh, deflection, max), {}, {}}, camera, kW, kH);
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
        renderer_->render({make_draw_mesh(mesh, deflection_from_rest(mesh, rest, grip_vertices(rest)), scale_m), {}, {}},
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

  const cv::Mat plain = renderer_->render(make_scene(frame, 0.1, false, false), camera, kW, kH);
  EXPECT_EQ(count(plain, cloud_colour), 0);
  EXPECT_EQ(count(plain, ghost_colour), 0);

  const cv::Mat with = renderer_->render(make_scene(frame, 0.1, true, true), camera, kW, kH);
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

TEST(ViewerRenderCommand, WritesEveryFrameAndFailsClearlyOnBadInput) {
  if (gpu::list_devices().empty()) GTEST_SKIP() << "no Vulkan device";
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
  const fs::path one = frames / "one.png";
  const CommandRun single = run_stickbend("render " + out.string() + " --frame 2 --ghost --cloud --out " + one.string());
  ASSERT_EQ(single.exit_code, 0) << single.output;
  EXPECT_EQ(cv::imread(one.string()).size(), cv::Size(1280, 720));

  const CommandRun absent = run_stickbend("render " + out.string() + " --frame 7 --out " + one.string());
  EXPECT_NE(absent.exit_code, 0);
  EXPECT_NE(absent.output.find("frame 7 has no mesh"), std::string::npos) << absent.output;

  const CommandRun no_meshes = run_stickbend("render " + temp_dir("cli_empty").string() + " --all --out " +
                                             frames.string());
  EXPECT_NE(no_meshes.exit_code, 0);
  EXPECT_NE(no_meshes.output.find("no meshes/ folder"), std::string::npos) << no_meshes.output;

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
  if (gpu::list_devices().empty()) GTEST_SKIP() << "no Vulkan device";
  const fs::path out = write_result("window", 3);
  const fs::path png = out / "screenshot.png";
  const CommandRun r = run_stickbend("view " + out.string() + " --frame 2 --size 1024x640 --frames 4 --screenshot " +
                                         png.string(),
                                     "STICKBEND_VALIDATION=1 xvfb-run -a -s '-screen 0 1280x800x24' ");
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
