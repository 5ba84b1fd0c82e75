#include "capture/shot.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

namespace fs = std::filesystem;

namespace {

sb::StereoCalibration small_calibration(int w, int h) {
  sb::StereoCalibration c;
  c.image_width = w;
  c.image_height = h;
  c.K0 << 500, 0, w / 2.0, 0, 500, h / 2.0, 0, 0, 1;
  c.K1 = c.K0;
  c.D0 = {0.01, -0.02, 0, 0, 0};
  c.D1 = {0, 0, 0, 0, 0};
  c.R = Eigen::AngleAxisd(0.1, sb::Vec3::UnitY()).toRotationMatrix();
  c.T = sb::Vec3(-0.7, 0.01, 0.02);
  return c;
}

// Writes a 3-frame 64x48 mono shot with frame 1 marked dropped.
fs::path write_small_shot(const std::string& name) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("shot_" + name);
  fs::remove_all(dir);
  sb::ShotInfo info;
  info.width = 64;
  info.height = 48;
  info.extra["notes"] = "test";
  info.labels = {{"player", "P7"}, {"stick", "X1 85"}};
  sb::ShotWriter writer(dir, info, small_calibration(64, 48));
  for (int i = 0; i < 3; ++i) {
    sb::StereoPair pair;
    if (i != 1) {
      pair.left = cv::Mat(48, 64, CV_8UC1, cv::Scalar(10 * i));
      pair.right = cv::Mat(48, 64, CV_8UC1, cv::Scalar(10 * i + 1));
    }
    writer.write_frame(pair, 1000 * i, 1000 * i + 3, i == 1);
  }
  EXPECT_FALSE(fs::exists(dir)) << "a shot must not appear under its name before finish()";
  writer.finish();
  return dir;
}

std::string open_error(const fs::path& dir) {
  try {
    sb::open_shot(dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void replace_in_file(const fs::path& p, const std::string& from, const std::string& to) {
  std::ifstream in(p);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  std::ofstream(p) << text;
}

}  // namespace

TEST(ShotFormat, WriteThenReadRoundTrip) {
  const fs::path dir = write_small_shot("roundtrip");
  const sb::Shot shot = sb::open_shot(dir);
  EXPECT_EQ(shot.info.frame_count, 3);
  EXPECT_EQ(shot.info.extra.at("notes"), "test");
  EXPECT_EQ(shot.info.labels, (std::map<std::string, std::string>{{"player", "P7"}, {"stick", "X1 85"}}));
  EXPECT_FALSE(shot.info.extra.contains("labels"));
  EXPECT_TRUE(shot.warnings.empty());
  EXPECT_TRUE(shot.frames[1].dropped);
  EXPECT_EQ(shot.frames[2].t1_ns, 2003);
  EXPECT_NEAR((shot.calibration.T - sb::Vec3(-0.7, 0.01, 0.02)).norm(), 0, 1e-12);
  EXPECT_NEAR(shot.calibration.D0[1], -0.02, 1e-12);
  const sb::StereoPair pair = sb::read_stereo_pair(shot, 2);
  EXPECT_EQ(pair.left.at<unsigned char>(5, 5), 20);
  EXPECT_EQ(pair.right.at<unsigned char>(5, 5), 21);
  EXPECT_THROW(sb::read_stereo_pair(shot, 1), sb::FrameError);
}

TEST(ShotFormat, MissingFrameIsReportedAndSkipped) {
  const fs::path dir = write_small_shot("missing");
  fs::remove(dir / "cam1" / "000002.png");
  const sb::Shot shot = sb::open_shot(dir);
  ASSERT_EQ(shot.warnings.size(), 1u);
  EXPECT_NE(shot.warnings[0].find("frame 2: image missing: cam1/000002.png"), std::string::npos) << shot.warnings[0];
  EXPECT_EQ(shot.missing_images(2), "image missing: cam1/000002.png");
  EXPECT_EQ(shot.missing_images(0), "");
  EXPECT_FALSE(shot.frames[2].usable());
  EXPECT_TRUE(shot.frames[0].usable());
}

// A camera's folder gone altogether is a broken shot, named, not every frame skipped.
TEST(ShotFormat, AMissingCameraFolderIsNamed) {
  const fs::path dir = write_small_shot("no_camera");
  fs::remove_all(dir / "cam1");
  try {
    sb::open_shot(dir);
    FAIL() << "a shot without its cam1 folder opened";
  } catch (const sb::FileError& e) {
    EXPECT_EQ(e.path(), dir / "cam1");
    EXPECT_NE(std::string(e.what()).find("missing: shot.json names the cameras' folders cam0 and cam1"),
              std::string::npos)
        << e.what();
  }
}

TEST(ShotFormat, CorruptAndWrongSizeImagesAreFrameErrors) {
  const fs::path dir = write_small_shot("corrupt");
  std::ofstream(dir / "cam0" / "000000.png") << "not a png";
  cv::imwrite((dir / "cam1" / "000002.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
  const sb::Shot shot = sb::open_shot(dir);
  try {
    sb::read_stereo_pair(shot, 0);
    FAIL() << "corrupt PNG accepted";
  } catch (const sb::FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
  try {
    sb::read_stereo_pair(shot, 2);
    FAIL() << "wrong-size image accepted";
  } catch (const sb::FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("10x10"), std::string::npos) << e.what();
  }
}

// A FIFO where a frame should be: reading it would wait for a writer for ever.
TEST(ShotFormat, AFrameThatIsAFifoIsAFrameErrorNotAHang) {
  const fs::path dir = write_small_shot("fifo");
  const fs::path frame = dir / "cam0" / "000002.png";
  fs::remove(frame);
  ASSERT_EQ(::mkfifo(frame.c_str(), 0600), 0);
  const sb::Shot shot = sb::open_shot(dir);
  try {
    sb::read_stereo_pair(shot, 2);
    FAIL() << "a FIFO read as a frame";
  } catch (const sb::FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(sb::read_stereo_pair(shot, 0));
}

TEST(ShotFormat, UnusableShotsAreClearErrors) {
  {
    const fs::path dir = write_small_shot("version");
    replace_in_file(dir / "shot.json", "\"version\": 1", "\"version\": 7");
    EXPECT_NE(open_error(dir).find("version 7 is unknown"), std::string::npos) << open_error(dir);
  }
  {
    const fs::path dir = write_small_shot("calsize");
    sb::write_stereo_calibration(dir / "calibration.yml", small_calibration(640, 480));
    EXPECT_NE(open_error(dir).find("calibration is for 640x480"), std::string::npos) << open_error(dir);
  }
  {
    const fs::path dir = write_small_shot("rows");
    replace_in_file(dir / "shot.json", "\"frame_count\": 3", "\"frame_count\": 4");
    EXPECT_NE(open_error(dir).find("3 rows"), std::string::npos) << open_error(dir);
  }
  EXPECT_NE(open_error(fs::path(STICKBEND_TEST_TMP) / "no_such_shot").find("not a directory"),
            std::string::npos);
}

// Issue 14.9 and 14.10: numbers that would be read as other plausible ones, trailing garbage,
// clocks running backwards, a directory for a file, a JPEG under a PNG's name.
TEST(ShotFormat, DamageThatLooksPlausibleIsAnError) {
  const auto error_after = [](const std::string& name, const std::string& file, const std::string& from,
                              const std::string& to) {
    const fs::path dir = write_small_shot(name);
    replace_in_file(dir / file, from, to);
    return open_error(dir);
  };
  EXPECT_NE(error_after("fraction", "shot.json", "\"version\": 1", "\"version\": 1.9").find("not a whole number"),
            std::string::npos);
  EXPECT_EQ(error_after("whole_float", "shot.json", "\"version\": 1", "\"version\": 1.0"), "");
  EXPECT_NE(error_after("huge", "shot.json", "\"frame_count\": 3", "\"frame_count\": 1e12").find("out of range"),
            std::string::npos);
  EXPECT_NE(error_after("huge_int", "shot.json", "\"width\": 64", "\"width\": 4294967360").find("out of range"),
            std::string::npos);
  EXPECT_NE(error_after("garbage", "frames.csv", "2,2000,2003,0", "2,2000,2003,0,oops").find("line 4 is malformed"),
            std::string::npos);
  EXPECT_NE(error_after("backwards", "frames.csv", "2,2000,2003,0", "2,-5,2003,0").find("timestamps go backwards"),
            std::string::npos);
  EXPECT_NE(error_after("labels", "shot.json", "\"P7\"", "7").find("'labels' must be an object of strings"),
            std::string::npos);
  // A dropped frame's timestamps do not count.
  EXPECT_EQ(error_after("dropped_clock", "frames.csv", "1,1000,1003,1", "1,0,0,1"), "");
  {
    const fs::path dir = write_small_shot("json_directory");
    fs::remove(dir / "shot.json");
    fs::create_directory(dir / "shot.json");
    EXPECT_NE(open_error(dir).find("is a directory"), std::string::npos) << open_error(dir);
  }
  {
    const fs::path dir = write_small_shot("jpeg");
    cv::imwrite((dir / "cam0" / "000002.jpg").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(20)));
    fs::rename(dir / "cam0" / "000002.jpg", dir / "cam0" / "000002.png");
    try {
      sb::read_stereo_pair(sb::open_shot(dir), 2);
      ADD_FAILURE() << "a JPEG named .png was read";
    } catch (const sb::FrameError& e) {
      EXPECT_NE(std::string(e.what()).find("not a PNG"), std::string::npos) << e.what();
    }
  }
}

TEST(ShotFormat, UnfinishedWriterLeavesOnlyPartialDirectory) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / "shot_unfinished";
  fs::remove_all(dir);
  {
    sb::ShotInfo info;
    info.width = 8;
    info.height = 8;
    sb::ShotWriter writer(dir, info, small_calibration(8, 8));
    writer.write_frame({cv::Mat(8, 8, CV_8UC1), cv::Mat(8, 8, CV_8UC1)}, 0, 0);
  }
  EXPECT_FALSE(fs::exists(dir));
}
