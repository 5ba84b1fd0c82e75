#include "capture/chessboard_calibration.h"
#include "geometry/files.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <functional>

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

// Issue 14.2: a calibration that cannot describe two cameras is an error naming the file and
// the field when it is read, never an OpenCV assert (or an abort in a worker) later.
TEST(StereoCalibrationFile, ImpossibleValuesAreErrorsNamingTheField) {
  const fs::path dir = temp_dir("calib-values");
  const sb::StereoCalibration good = sb::placeholder_calibration(64, 48);
  const fs::path path = dir / "calibration.yml";
  sb::write_stereo_calibration(path, good);
  EXPECT_NO_THROW(sb::read_stereo_calibration(path));

  const auto error_of = [&](const sb::StereoCalibration& c) -> std::string {
    sb::write_stereo_calibration(path, c);
    try {
      sb::read_stereo_calibration(path);
    } catch (const sb::FileError& e) {
      return e.what();
    }
    return "";
  };
  struct Case {
    const char* what;
    std::function<void(sb::StereoCalibration&)> spoil;
    const char* field;
  };
  const std::vector<Case> cases = {
      {"fx = 0", [](sb::StereoCalibration& c) { c.K0(0, 0) = 0; }, "'K0'"},
      {"all zeros", [](sb::StereoCalibration& c) { c.K1.setZero(); }, "'K1'"},
      {"negative fy", [](sb::StereoCalibration& c) { c.K1(1, 1) = -80; }, "'K1'"},
      {"bottom row", [](sb::StereoCalibration& c) { c.K0(2, 2) = 0; }, "'K0'"},
      {"6 coefficients", [](sb::StereoCalibration& c) { c.D0 = {0, 0, 0, 0, 0, 0}; }, "'D0'"},
      {"3 coefficients", [](sb::StereoCalibration& c) { c.D1 = {0, 0, 0}; }, "'D1'"},
      {"no rotation", [](sb::StereoCalibration& c) { c.R(0, 0) = 2; }, "'R'"},
      {"no baseline", [](sb::StereoCalibration& c) { c.T = sb::Vec3::Zero(); }, "'T'"},
  };
  for (const Case& k : cases) {
    sb::StereoCalibration c = good;
    k.spoil(c);
    const std::string e = error_of(c);
    EXPECT_NE(e.find(k.field), std::string::npos) << k.what << ": " << e;
    EXPECT_NE(e.find(path.string()), std::string::npos) << k.what << ": " << e;
  }
  for (const std::vector<double>& d : {std::vector<double>(4), std::vector<double>(8), std::vector<double>(12),
                                       std::vector<double>(14)}) {
    sb::StereoCalibration c = good;
    c.D0 = d;
    EXPECT_EQ(error_of(c), "") << d.size() << " coefficients are one of OpenCV's models";
  }

  // A truncated file: an error naming it, not an exception from OpenCV's parser.
  sb::write_stereo_calibration(path, good);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::ofstream(path, std::ios::trunc) << text.substr(0, text.size() / 2);
  try {
    sb::read_stereo_calibration(path);
    ADD_FAILURE() << "a truncated calibration was read";
  } catch (const sb::FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a FileError: " << e.what();
  }
}
