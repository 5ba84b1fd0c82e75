#include "capture/chessboard_calibration.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const fs::path kBoards = fs::path(STICKBEND_TEST_DATA) / "calibration" / "chessboard-640x512";

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

// The real pairs: OpenCV finds the board in 24 of 25, and its stereo RMS there is 0.18 px.
TEST(ChessboardCalibration, RealPairsReachOpenCvsAccuracy) {
  ASSERT_TRUE(fs::exists(kBoards)) << "no calibration data at " << kBoards << " (tests/data/README.md)";
  sb::ChessboardOptions o;
  o.square_m = 0.025;
  const auto r = sb::calibrate_chessboard(sb::glob_files((kBoards / "left*.jpg").string()),
                                          sb::glob_files((kBoards / "right*.jpg").string()), o);
  EXPECT_EQ(r.pairs.size(), 25u);
  EXPECT_EQ(r.pairs_used, 24);
  EXPECT_NEAR(r.stereo_rms_px, 0.18, 0.02);
  EXPECT_NEAR(r.mono_rms_px[0], 0.150, 0.02);
  EXPECT_NEAR(r.mono_rms_px[1], 0.162, 0.02);
  EXPECT_TRUE(r.warnings.empty());
  for (const auto& p : r.pairs) {
    if (p.used) {
      EXPECT_GT(p.rms_px, 0);
      EXPECT_LT(p.rms_px, 1.0) << p.left;
    } else {
      EXPECT_FALSE(p.rejected_because.empty());
    }
  }
  EXPECT_EQ(r.calibration.image_width, 640);
  EXPECT_EQ(r.calibration.image_height, 512);
  EXPECT_GT(r.calibration.baseline_m(), 0.0);
}

TEST(ChessboardCalibration, UnreadableImageIsAnErrorNamingIt) {
  ASSERT_TRUE(fs::exists(kBoards)) << "no calibration data at " << kBoards << " (tests/data/README.md)";
  const fs::path dir = temp_dir("calib-unreadable");
  for (int i = 1; i <= 3; ++i) {
    const std::string n = std::string(1, '0') + std::to_string(i) + ".jpg";
    fs::copy_file(kBoards / ("left" + n), dir / ("left" + n));
    fs::copy_file(kBoards / ("right" + n), dir / ("right" + n));
  }
  { std::ofstream(dir / "right02.jpg") << "not a jpeg"; }
  try {
    sb::calibrate_chessboard(sb::glob_files((dir / "left*.jpg").string()),
                             sb::glob_files((dir / "right*.jpg").string()));
    FAIL() << "expected CalibrationError";
  } catch (const sb::CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("right02.jpg"), std::string::npos) << e.what();
  }
}

TEST(ChessboardCalibration, BoardNeverFoundIsAnError) {
  const fs::path dir = temp_dir("calib-noboard");
  const cv::Mat blank(120, 160, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i) + ".png";
    cv::imwrite((dir / ("l" + n)).string(), blank);
    cv::imwrite((dir / ("r" + n)).string(), blank);
  }
  try {
    sb::calibrate_chessboard(sb::glob_files((dir / "l*.png").string()), sb::glob_files((dir / "r*.png").string()));
    FAIL() << "expected CalibrationError";
  } catch (const sb::CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 of 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sb::glob_files((dir / "nothing*.png").string()), sb::CalibrationError);
}
