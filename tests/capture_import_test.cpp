#include "capture/import.h"

#include "geometry/files.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

constexpr int kW = 64, kH = 48;

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path write_calibration(const fs::path& dir, int w, int h) {
  sb::StereoCalibration c;
  c.image_width = w;
  c.image_height = h;
  c.D0 = c.D1 = {0, 0, 0, 0, 0};
  c.T = sb::Vec3(-0.3, 0, 0);
  const fs::path path = dir / "calibration.yml";
  sb::write_stereo_calibration(path, c);
  return path;
}

// Frame i of camera cam: a distinct ramp, so a swapped or shifted frame is caught.
cv::Mat frame(int cam, int i, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x + 3 * y + 17 * i + 101 * cam);
  }
  return m;
}

void write_sequence(const fs::path& dir, const std::string& prefix, int cam, int n, int w = kW, int h = kH) {
  for (int i = 0; i < n; ++i) {
    cv::imwrite((dir / (prefix + sb::frame_file_name(i))).string(), frame(cam, i, w, h));
  }
}

sb::ImportOptions options(const std::string& left, const std::string& right, const fs::path& calibration) {
  sb::ImportOptions o;
  o.left = left;
  o.right = right;
  o.calibration = calibration;
  return o;
}

}  // namespace

TEST(Import, ImageSequencesBecomeAShotFrameForFrame) {
  const fs::path dir = temp_dir("import-seq");
  write_sequence(dir, "left_", 0, 5);
  write_sequence(dir, "right_", 1, 5);
  sb::ImportOptions o =
      options((dir / "left_*.png").string(), (dir / "right_*.png").string(), write_calibration(dir, kW, kH));
  o.fps = 100;
  const sb::ImportReport r = sb::import_shot(o, dir / "shot");
  EXPECT_EQ(r.frames, 5);
  EXPECT_EQ(r.trimmed_left + r.trimmed_right, 0);
  EXPECT_EQ(r.pixel_format, sb::PixelFormat::mono8);
  const sb::Shot shot = sb::open_shot(dir / "shot");
  ASSERT_EQ(shot.frames.size(), 5u);
  EXPECT_EQ(shot.frames[2].t0_ns, 20'000'000);
  for (int i = 0; i < 5; ++i) {
    const sb::StereoPair p = sb::read_stereo_pair(shot, i);
    EXPECT_EQ(cv::norm(p.left, frame(0, i), cv::NORM_INF), 0) << i;
    EXPECT_EQ(cv::norm(p.right, frame(1, i), cv::NORM_INF), 0) << i;
  }
}

TEST(Import, DifferentLengthsAreTrimmedAndReported) {
  const fs::path dir = temp_dir("import-trim");
  write_sequence(dir, "l", 0, 6);
  write_sequence(dir, "r", 1, 4);
  sb::ImportOptions o = options((dir / "l*.png").string(), (dir / "r*.png").string(), write_calibration(dir, kW, kH));
  const sb::ImportReport r = sb::import_shot(o, dir / "shot");
  EXPECT_EQ(r.frames, 4);
  EXPECT_EQ(r.trimmed_left, 2);
  EXPECT_EQ(r.trimmed_right, 0);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.back().find("trimmed to 4"), std::string::npos) << r.warnings.back();
  EXPECT_EQ(sb::open_shot(dir / "shot").frames.size(), 4u);
}

// A numbered list that lost an image pairs every later frame with the next one of the other
// side: refused, naming the frame without a partner, and nothing is written.
TEST(Import, NumberedListsThatDoNotPairFrameByFrameAreRefused) {
  const fs::path dir = temp_dir("import-gap");
  write_sequence(dir, "l", 0, 6);
  write_sequence(dir, "r", 1, 6);
  fs::remove(dir / ("l" + sb::frame_file_name(3)));
  sb::ImportOptions o = options((dir / "l*.png").string(), (dir / "r*.png").string(), write_calibration(dir, kW, kH));
  try {
    sb::import_shot(o, dir / "shot");
    FAIL() << "the lists were paired out of step";
  } catch (const sb::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("has no partner"), std::string::npos) << e.what();
    EXPECT_EQ(e.path().filename(), "r" + sb::frame_file_name(3)) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "shot"));
  // Cameras that number from different starts still pair.
  const fs::path shifted = temp_dir("import-shifted");
  write_sequence(shifted, "l", 0, 4);
  for (int i = 0; i < 4; ++i) cv::imwrite((shifted / ("r" + sb::frame_file_name(i + 1))).string(), frame(1, i));
  o = options((shifted / "l*.png").string(), (shifted / "r*.png").string(), write_calibration(shifted, kW, kH));
  EXPECT_EQ(sb::import_shot(o, shifted / "shot").frames, 4);
}

TEST(Import, DifferentSizesOrAWrongCalibrationAreClearErrors) {
  const fs::path dir = temp_dir("import-sizes");
  write_sequence(dir, "l", 0, 2);
  write_sequence(dir, "r", 1, 2, kW + 2, kH);
  sb::ImportOptions o = options((dir / "l*.png").string(), (dir / "r*.png").string(), write_calibration(dir, kW, kH));
  try {
    sb::import_shot(o, dir / "shot");
    FAIL() << "expected FileError";
  } catch (const sb::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("66x48"), std::string::npos) << e.what();
  }
  o.right = o.left;
  o.calibration = write_calibration(dir, 640, 480);
  try {
    sb::import_shot(o, dir / "shot");
    FAIL() << "expected FileError";
  } catch (const sb::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("640x480"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "shot"));
  o.left = (dir / "none*.png").string();
  EXPECT_THROW(sb::import_shot(o, dir / "shot"), sb::FileError);
}

TEST(Import, VideosUseTheirFrameRate) {
  const fs::path dir = temp_dir("import-video");
  for (int cam = 0; cam < 2; ++cam) {
    // FFV1 is lossless, so the imported frames equal the written ones.
    cv::VideoWriter v((dir / (cam == 0 ? "left.avi" : "right.avi")).string(), cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                      50.0, cv::Size(kW, kH), false);
    if (!v.isOpened()) GTEST_SKIP() << "OpenCV cannot write FFV1 video here";
    for (int i = 0; i < 7; ++i) v.write(frame(cam, i));
  }
  sb::ImportOptions o = options((dir / "left.avi").string(), (dir / "right.avi").string(), write_calibration(dir, kW, kH));
  const sb::ImportReport r = sb::import_shot(o, dir / "shot");
  EXPECT_EQ(r.frames, 7);
  EXPECT_DOUBLE_EQ(r.fps, 50.0);
  EXPECT_EQ(r.pixel_format, sb::PixelFormat::mono8);
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_EQ(cv::norm(sb::read_stereo_pair(shot, 6).right, frame(1, 6), cv::NORM_INF), 0);
}
