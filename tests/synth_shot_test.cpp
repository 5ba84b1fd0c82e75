// A synthetic shot end to end: the shot is valid, the calibration written matches the renderer
// (truth vertices project onto stick pixels in both views), and the bend follows the preset.
#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const fs::path& small_shot() {
  static const fs::path dir = [] {
    // One shot per test process: ctest runs each TEST in its own process, maybe in parallel.
    fs::path d = fs::path(STICKBEND_TEST_TMP) / ("synth_small_shot_" + std::to_string(::getpid()));
    fs::remove_all(d);
    sb::synth::SynthOptions o;
    o.frames = 12;
    o.samples_per_pixel = 1;
    sb::synth::synthesize_shot(o, d);
    return d;
  }();
  return dir;
}

// Stick pixels are the textured, brighter-than-sky pixels; project and sample the image.
int hits_on_bright_pixels(const sb::Shot& shot, int frame, int camera) {
  const sb::TriangleMesh truth = sb::read_triangle_mesh(shot.dir / "truth" / "meshes" / "000005.ply");
  (void)frame;
  const sb::StereoCalibration& c = shot.calibration;
  std::vector<cv::Point3d> points;
  for (const auto& v : truth.vertices) points.emplace_back(v.x(), v.y(), v.z());
  cv::Mat K, R = cv::Mat::eye(3, 3, CV_64F), T = cv::Mat::zeros(3, 1, CV_64F);
  cv::eigen2cv(camera == 0 ? c.K0 : c.K1, K);
  if (camera == 1) {
    cv::eigen2cv(c.R, R);
    cv::eigen2cv(Eigen::Matrix<double, 3, 1>(c.T), T);
  }
  cv::Mat rvec;
  cv::Rodrigues(R, rvec);
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, rvec, T, K, camera == 0 ? c.D0 : c.D1, pixels);
  const sb::StereoPair pair = sb::read_stereo_pair(shot, 5);
  const cv::Mat& image = camera == 0 ? pair.left : pair.right;
  int inside = 0, bright = 0;
  for (const auto& p : pixels) {
    const int u = static_cast<int>(p.x), v = static_cast<int>(p.y);
    if (u < 0 || v < 0 || u >= image.cols || v >= image.rows) continue;
    ++inside;
    if (image.at<std::uint8_t>(v, u) > 15) ++bright;
  }
  EXPECT_GT(inside, static_cast<int>(0.95 * static_cast<double>(points.size()))) << "the stick must stay in view";
  return inside > 0 ? 100 * bright / inside : 0;
}

}  // namespace

TEST(SynthShot, WritesAValidShotWithTruth) {
  const sb::Shot shot = sb::open_shot(small_shot());
  EXPECT_EQ(shot.info.frame_count, 12);
  EXPECT_EQ(shot.info.width, 672);
  EXPECT_EQ(shot.info.height, 608);
  EXPECT_TRUE(shot.warnings.empty());
  const sb::TriangleMesh truth0 = sb::read_triangle_mesh(shot.dir / "truth" / "meshes" / "000000.ply");
  const sb::TriangleMesh truth11 = sb::read_triangle_mesh(shot.dir / "truth" / "meshes" / "000011.ply");
  EXPECT_EQ(truth0.vertices.size(), truth11.vertices.size());
  EXPECT_EQ(truth0.triangles, truth11.triangles);
  EXPECT_TRUE(fs::exists(shot.dir / "truth" / "template" / "template.json"));
  EXPECT_TRUE(fs::exists(shot.dir / "truth" / "poses.csv"));
}

TEST(SynthShot, CalibrationMatchesTheRenderer) {
  const sb::Shot shot = sb::open_shot(small_shot());
  // Every projected truth vertex must land on a lit surface, not on the black sky; and the
  // sky fraction of the image must be small enough that "lit" means something.
  EXPECT_GT(hits_on_bright_pixels(shot, 5, 0), 97);
  EXPECT_GT(hits_on_bright_pixels(shot, 5, 1), 97);
}

TEST(SynthShot, TruthAnglesFollowThePreset) {
  std::ifstream in(small_shot() / "truth" / "angles.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,angle_ab_deg,angle_ac_deg");
  double max_ac = 0, first_ac = -1, last_ac = 0;
  while (std::getline(in, line)) {
    int f;
    double ab, ac;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf", &f, &ab, &ac), 3) << line;
    if (first_ac < 0) first_ac = ac;
    max_ac = std::max(max_ac, ac);
    last_ac = ac;
    EXPECT_LE(ab, ac + 0.5) << "A-B spans less shaft than A-C";
  }
  EXPECT_NEAR(max_ac, 26.5, 1.5) << "slapshot preset peaks at about 26.5 degrees A-C";
  EXPECT_LT(first_ac, max_ac - 3.0) << "the bend is still rising at the first frame";
  EXPECT_LT(last_ac, 0.3 * max_ac) << "22 ms after the peak the puck has left and the shaft recoiled";
}

TEST(SynthShot, MotionBlurChangesOnlyWhatMoves) {
  const fs::path base = fs::path(STICKBEND_TEST_TMP) / ("synth_blur_" + std::to_string(::getpid()));
  sb::synth::SynthOptions o;
  o.frames = 3;
  o.rig.width = 320;
  o.rig.height = 290;
  o.rig.focal_px = 480;
  o.noise_sigma = 0;
  sb::synth::synthesize_shot(o, base / "sharp");
  o.exposure_s = 1.0 / 300;  // nearly the whole frame period: the swing moves the blade ~1 cm
  sb::synth::synthesize_shot(o, base / "blurred");
  const sb::StereoPair sharp = sb::read_stereo_pair(sb::open_shot(base / "sharp"), 1);
  const sb::StereoPair blurred = sb::read_stereo_pair(sb::open_shot(base / "blurred"), 1);
  cv::Mat diff;
  cv::absdiff(sharp.left, blurred.left, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_GT(max_diff, 40) << "the moving stick must smear";
  EXPECT_LT(cv::countNonZero(diff > 20), diff.total() / 50) << "the still rink must not";
}

TEST(SynthShot, FramesToStartStraightIsTheFewestWithAStraightFirstFrame) {
  for (const char* name : {"slapshot", "wristshot"}) {
    const sb::synth::ShotPreset preset = sb::synth::shot_preset(name);
    const double fps = sb::synth::RigParams{}.fps;
    const int fewest = sb::synth::frames_to_start_straight(preset, fps);
    const auto first_frame_bend = [&](int frames) {
      return sb::synth::bend_angle_ac_at(preset, -sb::synth::peak_frame(preset, frames) / fps);
    };
    EXPECT_EQ(first_frame_bend(fewest), 0.0) << name;
    EXPECT_GT(first_frame_bend(fewest - 1), 0.0) << name;
    EXPECT_LE(fewest, 60) << name << ": the demo's default shot starts straight";
  }
}

// A shot whose peak lies past its end is the first frames of the longer shot with that peak,
// image for image and truth for truth: the tests' short shots that start straight rely on it.
TEST(SynthShot, PeakPastTheEndIsThePrefixOfTheLongerShot) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("synth_prefix_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sb::synth::SynthOptions whole;
  whole.frames = 10;
  whole.samples_per_pixel = 1;
  whole.rig.width = 224;
  whole.rig.height = 200;
  whole.rig.focal_px /= 3;
  sb::synth::SynthOptions prefix = whole;
  prefix.frames = 3;
  prefix.peak_frame = sb::synth::peak_frame(whole);
  EXPECT_EQ(*prefix.peak_frame, 4);
  sb::synth::synthesize_shot(whole, dir / "whole");
  sb::synth::synthesize_shot(prefix, dir / "prefix");
  const sb::Shot a = sb::open_shot(dir / "whole"), b = sb::open_shot(dir / "prefix");
  ASSERT_EQ(b.frames.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    const sb::StereoPair pa = sb::read_stereo_pair(a, f), pb = sb::read_stereo_pair(b, f);
    EXPECT_EQ(cv::norm(pa.left, pb.left, cv::NORM_INF), 0.0) << f;
    EXPECT_EQ(cv::norm(pa.right, pb.right, cv::NORM_INF), 0.0) << f;
    const std::string mesh = "truth/meshes/00000" + std::to_string(f) + ".ply";
    EXPECT_EQ(sb::read_triangle_mesh(a.dir / mesh).vertices, sb::read_triangle_mesh(b.dir / mesh).vertices) << f;
  }
  sb::synth::SynthOptions far = whole;
  far.peak_frame = 300000;
  EXPECT_THROW(sb::synth::synthesize_shot(far, dir / "far"), std::invalid_argument);
  fs::remove_all(dir);
}

// The two bend models along the shaft, from the bent centre line's tangent: both reach the A-C
// angle asked for; three-point's curvature peaks at the bottom hand and is gone at both ends,
// the cantilever's is largest just past the top hand (straight above it) and falls toward the
// blade.
TEST(BendModel, CantileverCurvesMostAtTheTopHandThreePointAtTheBottomHand) {
  const sb::StickTemplate stick = sb::build_template(sb::make_procedural_stick(sb::StickParams{})).stick;
  const sb::TemplateLabels& labels = stick.labels;
  const double length = labels.shaft_length, angle = 26.5 * M_PI / 180;
  for (const sb::synth::BendModel model : {sb::synth::BendModel::three_point, sb::synth::BendModel::cantilever}) {
    sb::synth::ShotPreset preset = sb::synth::shot_preset("slapshot");
    preset.bend_model = model;
    const auto tangent = [&](double s) { return sb::synth::bent_shaft_frame(labels, preset, angle, s).rotation.col(0); };
    const auto turn = [&](double s0, double s1) {
      return std::acos(std::clamp(tangent(s0).dot(tangent(s1)), -1.0, 1.0));
    };
    const auto curvature = [&](double s) { return turn(s - 0.01, s + 0.01) / 0.02; };
    SCOPED_TRACE(sb::synth::to_string(model));
    EXPECT_NEAR(turn(labels.markers[0].fraction * length, labels.markers[2].fraction * length), angle, 1e-6);
    const double top = preset.top_hand * length, bottom = preset.bottom_hand * length;
    if (model == sb::synth::BendModel::cantilever) {
      EXPECT_LT(turn(0.0, top - 0.01), 1e-9) << "clamped: straight above the top hand";
      EXPECT_GT(curvature(top + 0.02), 1.2 * curvature(bottom));
      EXPECT_GT(curvature(bottom), 1.2 * curvature(length - 0.1));
    } else {
      EXPECT_GT(curvature(bottom), 1.5 * curvature(top + 0.05));
      EXPECT_GT(curvature(bottom), 1.5 * curvature(length - 0.1));
    }
  }
  EXPECT_EQ(sb::synth::bend_model_from_string("cantilever"), sb::synth::BendModel::cantilever);
  EXPECT_THROW(sb::synth::bend_model_from_string("four-point"), std::invalid_argument);
}
