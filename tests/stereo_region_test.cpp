// Stereo restricted to the stick's region (stereo_region: the motion mask and the last shape)
// against the whole image, on a short synthetic slap shot with the truth's previous frame as the
// last shape. One shot per process (its directory is named by the pid).
#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "geometry/stats.h"
#include "pipeline/frame_pipeline.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/stereo.h"
#include "reconstruction/surface_correspondence.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("stereo_region_" + std::to_string(::getpid())); }

// 14 frames peaking at frame 8: the fastest frames of the swing, where the stick moves most
// between frames, at one sample a pixel (a few seconds to render).
struct ShotData {
  Shot shot;
  StereoRectification rectification;
};
const ShotData& shot_data() {
  static const ShotData data = [] {
    fs::remove_all(scratch());
    synth::SynthOptions o;
    o.frames = 14;
    o.peak_frame = 8;
    o.samples_per_pixel = 1;
    synth::synthesize_shot(o, scratch());
    ShotData d;
    d.shot = open_shot(scratch());
    d.rectification = make_rectification(d.shot.calibration);
    return d;
  }();
  return data;
}

class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(scratch()); }
};
const auto* cleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

TriangleMesh truth_mesh(int frame) {
  char name[16];
  std::snprintf(name, sizeof name, "%06d.ply", frame);
  return read_triangle_mesh(scratch() / "truth" / "meshes" / name);
}

cv::Point rectified_pixel(const StereoRectification& r, const Vec3& point) {
  const cv::Point2d q = rectified_left_pixel(r, point);
  return {static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y))};
}

// A restricted run against the whole image's, over the points of the whole image's run that the
// restricted one could have (rectified pixel in the rectangle, disparity in the window) and that
// the pipeline keeps (on a moving pixel).
struct Agreement {
  std::size_t expected = 0;
  std::size_t present = 0;  // a point at that pixel, its disparity within 1 px
  std::size_t same = 0;     // ... the very same disparity: the same point
  std::size_t added = 0;    // restricted points on moving pixels where the whole image had none
  double present_share() const { return static_cast<double>(present) / static_cast<double>(expected); }
  double same_share() const { return static_cast<double>(same) / static_cast<double>(expected); }

  void add(const StereoRectification& r, const cv::Mat& mask, const StereoResult& whole, const StereoResult& part) {
    const float lo = static_cast<float>(part.min_disparity);
    const float hi = static_cast<float>(part.min_disparity + part.num_disparities - 1);
    const auto moving = [&](const Pixel& p) { return mask.at<std::uint8_t>(p.v, p.u) != 0; };
    for (std::size_t i = 0; i < whole.cloud.size(); ++i) {
      const cv::Point p = rectified_pixel(r, whole.cloud.points[i]);
      const float d = whole.disparity.at<float>(p);
      if (!moving(whole.cloud.pixels[i]) || !part.rect.contains(p) || d < lo || d > hi) continue;
      ++expected;
      const float e = part.disparity.at<float>(p);
      if (std::isfinite(e) && std::abs(e - d) <= 1.0f) ++present;
      if (e == d) ++same;
    }
    for (std::size_t j = 0; j < part.cloud.size(); ++j) {
      const cv::Point p = rectified_pixel(r, part.cloud.points[j]);
      if (moving(part.cloud.pixels[j]) && !std::isfinite(whole.disparity.at<float>(p))) ++added;
    }
  }
};

std::ostream& operator<<(std::ostream& os, const Agreement& a) {
  return os << "of " << a.expected << " moving points there, " << 100 * a.present_share() << "% within 1 px, "
            << 100 * a.same_share() << "% the same; " << a.added << " added";
}

// Stereo points on the stick (moving, within 1 cm of the truth mesh): how many, and their
// median distance to it.
struct OnStick {
  std::size_t points = 0;
  std::vector<double> distance_mm;
  void add(EmbreeClosestPoint& truth, const cv::Mat& mask, const StereoResult& s) {
    const PruneResult moving = prune_by_mask(s.cloud, mask);
    for (const SurfacePoint& p : truth.run(moving.cloud.points, RigidPose{}).closest) {
      if (p.distance >= 0.01) continue;
      ++points;
      distance_mm.push_back(1000 * p.distance);
    }
  }
};

// The region against the whole image, frame by frame. The crop alone (the region's rectangle,
// the whole window) gives the same disparities but where SGBM's paths, which start afresh at
// the crop's edges, have not forgotten them: at least 99.8% of the moving points within 1 px,
// 99.5% the same (measured 99.96% and 99.72%; on the 60-frame demo shot 99.89% and 99.74%). The
// narrower window changes SGBM's aggregated costs themselves (each path's step penalty counts
// from its cheapest disparity, which now lies in the window), so the disparities differ on more
// pixels: at least 97.5% within 1 px and 88% the same (measured 98.8% and 92.5%; demo shot 98.1%
// and 89.2%). Against the truth the stick keeps as many points (at least 99% of the whole
// image's, measured 104%; demo shot 111%) as close to it (median within 0.1 mm, measured 0.01 mm
// further; demo shot 0.04 mm nearer). No point comes from outside the rectangle.
TEST(StereoRegion, RestrictedMatchesTheWholeImageOnTheStick) {
  const ShotData& d = shot_data();
  const StereoRectification& r = d.rectification;
  const StereoCalibration& c = d.shot.calibration;
  const StereoOptions options;
  int full_min = 0, full_num = 0;
  disparity_window(r, options, full_min, full_num);
  CpuMotionMask motion;
  std::vector<double> whole_ms, restricted_ms, areas, windows;
  Agreement crop_agreement, region_agreement;
  OnStick whole_stick, region_stick;
  for (int f = 1; f < static_cast<int>(d.shot.frames.size()); ++f) {
    const StereoPair previous = read_stereo_pair(d.shot, f - 1), pair = read_stereo_pair(d.shot, f);
    const MotionMaskResult mask = motion.run(previous.left, pair.left);
    ASSERT_TRUE(mask.ok) << mask.failure;
    const StereoRegion region =
        stereo_region(r, options, mask.mask, truth_mesh(f - 1).vertices, StereoRegionOptions{.depth_band = true});
    ASSERT_FALSE(region.whole_image());
    ASSERT_TRUE(region.has_window());
    StereoRegion crop = region;
    crop.min_disparity = full_min;
    crop.num_disparities = full_num;
    const StereoResult whole = compute_stereo_cloud(r, c, pair.left, pair.right, options);
    const StereoResult cropped = compute_stereo_cloud(r, c, pair.left, pair.right, options, crop);
    const StereoResult restricted = compute_stereo_cloud(r, c, pair.left, pair.right, options, region);
    ASSERT_TRUE(whole.ok && cropped.ok && restricted.ok) << whole.failure << cropped.failure << restricted.failure;
    EXPECT_EQ(whole.rect, cv::Rect(0, 0, c.image_width, c.image_height));
    EXPECT_EQ(restricted.rect, region.rect);
    EXPECT_EQ(restricted.min_disparity, region.min_disparity);
    EXPECT_EQ(restricted.num_disparities, region.num_disparities);
    whole_ms.push_back(whole.wall_ms);
    restricted_ms.push_back(restricted.wall_ms);
    areas.push_back(static_cast<double>(region.rect.area()));
    windows.push_back(region.num_disparities);

    crop_agreement.add(r, mask.mask, whole, cropped);
    region_agreement.add(r, mask.mask, whole, restricted);
    EmbreeClosestPoint truth;
    truth.set_surface(truth_mesh(f));
    whole_stick.add(truth, mask.mask, whole);
    region_stick.add(truth, mask.mask, restricted);

    for (const Vec3& x : restricted.cloud.points)
      ASSERT_TRUE(region.rect.contains(rectified_pixel(r, x))) << "frame " << f << ": a point outside " << region.rect;
    cv::Mat outside = restricted.disparity.clone();
    outside(region.rect).setTo(std::numeric_limits<float>::quiet_NaN());
    EXPECT_EQ(cv::countNonZero(outside == outside), 0) << "frame " << f << ": disparities outside the rectangle";
  }
  const double whole_mm = median(whole_stick.distance_mm), region_mm = median(region_stick.distance_mm);
  std::cout << "stereo, " << whole_ms.size() << " frames: whole image (" << c.image_width << " x " << c.image_height
            << ", " << full_num << " disparities) median " << median(whole_ms) << " ms; region median "
            << median(restricted_ms) << " ms (rectangle " << median(areas) << " px, "
            << 100 * median(areas) / (c.image_width * c.image_height) << "% of the image, " << median(windows)
            << " disparities)\n  the crop alone, " << crop_agreement << "\n  the region, " << region_agreement
            << "\n  on the stick: " << whole_stick.points << " points, median " << whole_mm
            << " mm from the truth, whole image; " << region_stick.points << ", median " << region_mm
            << " mm, region\n";
  EXPECT_GE(crop_agreement.present_share(), 0.998);
  EXPECT_GE(crop_agreement.same_share(), 0.995);
  EXPECT_GE(region_agreement.present_share(), 0.975);
  EXPECT_GE(region_agreement.same_share(), 0.88);
  EXPECT_GE(static_cast<double>(region_stick.points), 0.99 * static_cast<double>(whole_stick.points));
  EXPECT_LT(region_mm, whole_mm + 0.1);
}

// FramePipeline matches where its motion mask and the track's shape say, and the whole image
// with restrict_stereo off; the frame goes on through the stages either way.
TEST(StereoRegion, ThePipelineMatchesTheRegionOfTheMaskAndTheTrack) {
  const ShotData& d = shot_data();
  const StickTemplate stick = load_template(scratch() / "truth" / "template");
  PipelineOptions whole_image;
  whole_image.restrict_stereo = false;
  FramePipeline restricted(stick, d.shot.calibration, Backend::cpu, nullptr);
  FramePipeline whole(stick, d.shot.calibration, Backend::cpu, nullptr, whole_image);
  constexpr int kFrame = 6;
  const StereoPair previous = read_stereo_pair(d.shot, kFrame - 1), pair = read_stereo_pair(d.shot, kFrame);
  const MotionMaskResult mask = CpuMotionMask().run(previous.left, pair.left);
  ASSERT_TRUE(mask.ok) << mask.failure;
  Track track;
  track.good(truth_mesh(kFrame - 1).vertices, RigidPose{});
  const StereoRegion region = stereo_region(d.rectification, StereoOptions{}, mask.mask, track.shape);
  const FrameResult r = restricted.run(pair.left, pair.right, previous.left, track);
  ASSERT_TRUE(r.ok) << r.failure;
  int full_min = 0, full_num = 0;
  disparity_window(d.rectification, StereoOptions{}, full_min, full_num);
  EXPECT_EQ(r.stereo_rect, region.rect);
  EXPECT_EQ(r.stereo_disparities, region.has_window() ? region.num_disparities : full_num);
  const FrameResult w = whole.run(pair.left, pair.right, previous.left, track);
  ASSERT_TRUE(w.ok) << w.failure;
  EXPECT_EQ(w.stereo_rect, cv::Rect(0, 0, d.shot.calibration.image_width, d.shot.calibration.image_height));
  EXPECT_EQ(w.stereo_disparities, full_num);
  // The first frame of a track: the mask's rectangle over the full window.
  const FrameResult first = restricted.run(pair.left, pair.right, previous.left, Track{});
  EXPECT_EQ(first.stereo_rect, stereo_region(d.rectification, StereoOptions{}, mask.mask, {}).rect);
  EXPECT_EQ(first.stereo_disparities, full_num);
  std::cout << "frame " << kFrame << ": stereo " << r.ms.at("stereo") << " ms, " << r.stereo_points << " points ("
            << r.moving_points << " moving) in the region; " << w.ms.at("stereo") << " ms, " << w.stereo_points
            << " points (" << w.moving_points << " moving) over the whole image\n";
}

}  // namespace
}  // namespace sb
