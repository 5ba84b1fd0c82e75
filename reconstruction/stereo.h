// Stereo point cloud of one frame: rectify from the calibration, match (OpenCV StereoSGBM 3-way
// here; SGM in reconstruction/sgm.h), reproject into camera-0 coordinates. Every point keeps
// the left-image (unrectified camera-0) pixel its rectified pixel was sampled from, so
// image-space masks apply to it.
#pragma once

#include <opencv2/core/mat.hpp>

#include <optional>
#include <string>
#include <vector>

#include "capture/stereo_calibration.h"
#include "geometry/types.h"

namespace sb {

struct SgbmOptions {
  int min_disparity = 0;
  int num_disparities = 64;  // a multiple of 16
  int block_size = 5;        // odd
  int p1_factor = 8;         // P1 = p1_factor * block_size^2 (mono), OpenCV's usual choice
  int p2_factor = 32;        // P2 = p2_factor * block_size^2
  int disp12_max_diff = 1;
  int uniqueness_ratio = 10;
  int speckle_window_size = 100;
  int speckle_range = 2;
  int pre_filter_cap = 63;
};

// Disparity of an already rectified pair (mono8): CV_32F in pixels, NaN where SGBM had no
// valid match. Used on its own for the Middlebury check.
cv::Mat compute_disparity(const cv::Mat& left_rectified, const cv::Mat& right_rectified, const SgbmOptions& options);

struct StereoOptions {
  // Working depth range (m, along camera 0's axis): sets SGBM's disparity window from the
  // rectified focal length and baseline, so no disparity is hard-coded.
  double min_depth_m = 1.8;
  double max_depth_m = 4.5;
  SgbmOptions sgbm;  // min_disparity / num_disparities are overwritten from the depth range
  // Points outside the depth range after reprojection are dropped too.
  bool clip_to_depth_range = true;
  // With a StereoRegion: context matched around its rectangle and cut off afterwards. SGBM's
  // cost paths start afresh at the crop's edges, so the disparities they reach differ from the
  // whole image's until the paths forget where they started; 16 px gives nearly all of them
  // back (reconstruction/README.md, "Stereo", has the margins measured).
  int region_margin_px = 16;
};

// Where matching runs: a rectangle of the rectified left image and a disparity window
// [min_disparity, min_disparity + num_disparities). The default (an empty rectangle, no
// disparities) is the whole image over StereoOptions' depth range.
struct StereoRegion {
  cv::Rect rect;
  int min_disparity = 0;
  int num_disparities = 0;
  bool whole_image() const { return rect.empty(); }
  bool has_window() const { return num_disparities > 0; }
};

// Rectification maps computed once per calibration.
struct StereoRectification {
  cv::Mat map0x, map0y, map1x, map1y;
  cv::Mat R0;        // rotation camera 0 -> rectified camera 0
  cv::Mat P0, P1;    // rectified projections
  cv::Mat Q;         // disparity-to-depth
  double focal_px = 0;    // rectified focal length
  double baseline_m = 0;
  bool vertical = false;  // rectified pair is vertical (not supported: throws)
};
StereoRectification make_rectification(const StereoCalibration& calibration);

struct StereoResult {
  bool ok = false;
  std::string failure;     // why the frame produced no cloud
  PointCloud cloud;        // camera-0 frame, meters; pixels = left (unrectified) image pixels
  cv::Mat disparity;       // CV_32F, rectified left geometry, NaN = invalid
  cv::Rect rect;           // rectified left pixels matched (the whole image without a region)
  int min_disparity = 0, num_disparities = 0;
  std::size_t valid_disparities = 0;
  std::size_t gated_points = 0;  // points left out for a static pixel (GpuSgmStereo::run_moving)
  std::size_t dropped_non_finite = 0;  // NaN/inf disparities or reprojections
  std::size_t dropped_out_of_range = 0;
  double rectify_ms = 0, match_ms = 0, reproject_ms = 0, wall_ms = 0;
  std::optional<double> gpu_ms;  // the GPU stage's, from timestamps
};

// The SGBM disparity window [min, min + num) that covers [min_depth, max_depth].
void disparity_window(const StereoRectification& rectification, const StereoOptions& options, int& min_disparity,
                      int& num_disparities);

// The pixel of a camera-0 point in the rectified left image (P0 applied to R0 x).
cv::Point2d rectified_left_pixel(const StereoRectification& rectification, const Vec3& point);

struct StereoRegionOptions {
  // Moving blobs narrower than 2 noise_px + 1 px either way are left out (an erosion): sensor
  // noise over the mask's threshold marks lone pixels, 3 x 3 after the mask's own max filter,
  // scattered over the whole view, which would stretch the rectangle to the image's corners
  // (reconstruction/README.md, "Stereo"). The stick's and the player's blobs are wider.
  int noise_px = 2;
  // The mask's and the shape's rectangles grow by this much: the mask, remapped with nearest
  // neighbours, is off by up to a pixel; SGBM's 5 px block reaches 2 px further; and a shape
  // vertex is not the stick's edge (the shaft is about 3 cm, some 10 px, across at 2.7 m).
  int dilation_px = 8;
  // The last shape's rectified depth band grows by this much each way: a blade at 30 m/s moves
  // 11 cm a frame, toward or away from the cameras; twice that leaves room for a frame lost
  // (the track then keeps the older shape) and for the bend springing back.
  double depth_margin_m = 0.25;
  // Narrow the window to that band. A narrower window changes SGBM's path costs (each step's
  // penalty counts from the cheapest disparity in the window), and the release frames react
  // either way; on, since the full window takes the process test's shaft RMS over its bound
  // (reconstruction/README.md, "Stereo", has both effects measured).
  bool depth_band = true;
};

// Where the stick can be this frame: the bounding rectangle of the motion mask (unrectified
// left image, CV_8U, non-zero = moving) remapped into the rectified left image, less its noise,
// and of the last shape (template vertices, camera 0, m) projected there, each dilated; the
// disparity window of the shape's rectified depth band, clipped to the options' depth range.
// An empty shape (the first frame of a track) gives the full window; an empty mask and shape,
// the whole image.
StereoRegion stereo_region(const StereoRectification& rectification, const StereoOptions& stereo,
                           const cv::Mat& motion_mask, const std::vector<Vec3>& last_shape,
                           const StereoRegionOptions& options = {});

// Every pixel the same: a capped lens, no light, a dead camera.
bool is_blank(const cv::Mat& image);

// Why a pair cannot give a cloud: not at the calibration's size, a blank image, the same image
// twice; empty if it can. compute_stereo_cloud checks it first; the pipeline too, before the
// motion mask, which a blank image would fail with a less telling reason.
std::string stereo_input_problem(const StereoCalibration& calibration, const cv::Mat& left, const cv::Mat& right);

// A camera image as the stages read it: mono8 as it is, BGR (rgb8 shots) converted to grey.
cv::Mat to_mono(const cv::Mat& image);

// left/right: mono8 (or BGR, converted) images of cameras 0 and 1 at the calibration's size.
// A blank image, or identical images (one camera's frame twice), fail the frame with the reason.
// With a region, SGBM matches a crop of both rectified images to the same columns (disparities,
// differences of x, stay as they are) over the region's window: the rectangle, widened by
// StereoOptions::region_margin_px, and further left by the window's largest disparity, which
// the rectangle's left column matches against (right by the most negative one, where the window
// has any). The disparity map stays full size, NaN outside the rectangle; the points keep their
// left-image pixels.
StereoResult compute_stereo_cloud(const StereoRectification& rectification, const StereoCalibration& calibration,
                                  const cv::Mat& left, const cv::Mat& right, const StereoOptions& options = {},
                                  const StereoRegion& region = {});

// Reprojection on its own (exposed so bad disparities can be tested): disparity in rectified
// left geometry, CV_32F, NaN/inf/<= 0 entries dropped.
StereoResult reproject_disparity(const StereoRectification& rectification, const StereoCalibration& calibration,
                                 const cv::Mat& disparity, const StereoOptions& options = {});

// The stereo stage: a frame's raw camera images in, its cloud out, matched over a region (the
// default: the whole image over the depth range). SgbmStereo (OpenCV), CpuSgmStereo and
// GpuSgmStereo (reconstruction/sgm.h) implement it.
class StereoStage {
 public:
  virtual ~StereoStage() = default;
  virtual StereoResult run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region) = 0;
  virtual std::string name() const = 0;  // report.json's "stereo"
};

class SgbmStereo final : public StereoStage {
 public:
  SgbmStereo(const StereoRectification& rectification, const StereoCalibration& calibration, StereoOptions options = {})
      : rectification_(rectification), calibration_(calibration), options_(std::move(options)) {}
  StereoResult run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region) override;
  std::string name() const override { return "opencv-sgbm"; }

 private:
  const StereoRectification& rectification_;
  const StereoCalibration& calibration_;
  StereoOptions options_;
};

// Whether a pair is in the calibration's order. The calibration's rectification lines up the
// rows of the pair in its own order only: ORB features are matched across the rectified pair
// as given and exchanged, and the order with several times more matches along a row wins;
// its disparities (x_left - x_right less the principal points' shift, f B / Z) must also have
// the sign of the calibration's baseline. Swapped cameras (in shot.json, the folders, or
// `import --left/--right`) otherwise pass: the depth-limited SGBM still finds plausible
// matches, so the cloud alone does not show it.
struct StereoOrderCheck {
  bool decided = false;  // false: too few matches to tell
  std::string problem;   // empty: in order (where decided)
  std::size_t matches = 0;          // features matched along a row, as given
  double median_disparity_px = 0;   // their median disparity, signed as f B / Z
};
StereoOrderCheck check_stereo_order(const StereoRectification& rectification, const cv::Mat& left,
                                    const cv::Mat& right);

}  // namespace sb
