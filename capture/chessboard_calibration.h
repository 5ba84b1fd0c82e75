// Stereo calibration from chessboard image pairs: detection with sub-pixel refinement, each
// camera calibrated alone, then the stereo extrinsics with the intrinsics fixed.
#pragma once

#include "capture/stereo_calibration.h"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb {

struct ChessboardOptions {
  int inner_cols = 9;            // inner corners along the board's long side
  int inner_rows = 6;
  double square_m = 0.025;       // edge of one square, meters: sets the scale of T
  // cornerSubPix half-window (search window 2*11+1 px), OpenCV's stereo_calib sample: on the
  // shared 640x512 pairs it gives OpenCV's reference RMS (docs/capture.md, "Commands").
  int subpixel_half_window = 11;
  double warn_stereo_rms_px = 0.5;  // above this the rig or the images deserve a second look
};

struct CalibrationPair {
  std::filesystem::path left;
  std::filesystem::path right;
  bool used = false;
  std::string rejected_because;  // empty when used
  double rms_px = 0;             // stereo reprojection RMS of this pair (used pairs only)
};

struct ChessboardCalibrationResult {
  StereoCalibration calibration;
  std::vector<CalibrationPair> pairs;
  int pairs_used = 0;
  double mono_rms_px[2] = {0, 0};
  double stereo_rms_px = 0;
  std::vector<std::string> warnings;
};

// Thrown when the images cannot give a calibration (unreadable, wrong size, too few boards).
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sorted files matching a shell pattern ("dir/left*.jpg"); an error names a pattern that
// matches nothing.
std::vector<std::filesystem::path> glob_files(const std::string& pattern);

// Calibrates from left[i], right[i] pairs (same count, same image size).
ChessboardCalibrationResult calibrate_chessboard(const std::vector<std::filesystem::path>& left,
                                                 const std::vector<std::filesystem::path>& right,
                                                 const ChessboardOptions& options = {});

}  // namespace sb
