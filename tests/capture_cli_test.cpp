// The stickbend program's calibrate, import, cameras and capture commands, as a user runs them.
#include "capture/shot.h"

#include <gtest/gtest.h>

#include "cli_test_support.h"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <array>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <regex>
#include <thread>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const fs::path kBoards = fs::path(STICKBEND_TEST_DATA) / "calibration" / "chessboard-640x512";

using sb::testing::CommandRun;
CommandRun run(const std::string& args) { return sb::testing::run_stickbend(args, "timeout 120 "); }

// Starts the program in the background (output to `log`), for tests that signal it.
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv = {const_cast<char*>(STICKBEND_EXE)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(STICKBEND_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

// The exit code, or -1 when it had to be killed after `seconds`.
int wait_for_exit(pid_t pid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

double number_after(const std::string& text, const std::string& prefix) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(prefix + R"(\s*([0-9.]+))"))) return -1;
  return std::stod(m[1].str());
}

constexpr int kW = 64, kH = 48;

cv::Mat frame(int cam, int i, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x * 3 + y * 5 + i * 7 + cam * 50) % 256);
  }
  return m;
}

fs::path write_calibration(const fs::path& dir, int w, int h) {
  sb::StereoCalibration c;
  c.image_width = w;
  c.image_height = h;
  c.D0 = c.D1 = {0, 0, 0, 0, 0};
  c.T = sb::Vec3(0.2, 0, 0);
  const fs::path p = dir / ("calibration_" + std::to_string(w) + "x" + std::to_string(h) + ".yml");
  sb::write_stereo_calibration(p, c);
  return p;
}

void write_sequence(const fs::path& dir, const std::string& prefix, int cam, int n, int w = kW, int h = kH) {
  for (int i = 0; i < n; ++i) {
    cv::imwrite((dir / (prefix + sb::frame_file_name(i))).string(), frame(cam, i, w, h));
  }
}

TEST(CaptureCli, HelpListsTheCommands) {
  for (const char* sub : {"calibrate", "import", "cameras", "capture", "capture-bench"}) {
    const CommandRun help = run(std::string(sub) + " --help");
    EXPECT_EQ(help.exit_code, 0) << sub;
    EXPECT_NE(help.output.find("Usage"), std::string::npos) << sub;
  }
}

TEST(CaptureCli, CalibrateTheChessboardPairsInTestData) {
  ASSERT_TRUE(fs::exists(kBoards)) << "no calibration data at " << kBoards << " (tests/data/README.md)";
  const fs::path dir = temp_dir("cli_calibrate");
  const CommandRun r =
      run("calibrate --left '" + (kBoards / "left*.jpg").string() + "' --right '" + (kBoards / "right*.jpg").string() +
          "' --board 9x6 --square 0.025 --out " + (dir / "calibration.yml").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pairs used: 24 of 25"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rejected"), std::string::npos) << "the rejected pair and why:\n" << r.output;
  EXPECT_NEAR(number_after(r.output, "stereo RMS \\(intrinsics fixed\\):"), 0.18, 0.02) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  const sb::StereoCalibration c = sb::read_stereo_calibration(dir / "calibration.yml");
  EXPECT_EQ(c.image_width, 640);
  EXPECT_EQ(c.image_height, 512);
  EXPECT_GT(c.baseline_m(), 0.0);
}

TEST(CaptureCli, CalibrateBadInputIsAClearError) {
  const fs::path dir = temp_dir("cli_calibrate_bad");
  const cv::Mat blank(120, 160, CV_8UC1, cv::Scalar(128));
  for (const char* name : {"l0.png", "l1.png", "l2.png", "r0.png", "r1.png", "r2.png"}) {
    cv::imwrite((dir / name).string(), blank);
  }
  const std::string out = (dir / "calibration.yml").string();
  const CommandRun never = run("calibrate --left '" + (dir / "l*.png").string() + "' --right '" +
                               (dir / "r*.png").string() + "' --square 0.025 --out " + out);
  EXPECT_NE(never.exit_code, 0);
  EXPECT_NE(never.output.find("error"), std::string::npos) << never.output;
  EXPECT_NE(never.output.find("board"), std::string::npos) << "says the board was not found:\n" << never.output;
  { std::ofstream(dir / "r1.png") << "not a png"; }
  const CommandRun unreadable = run("calibrate --left '" + (dir / "l*.png").string() + "' --right '" +
                                    (dir / "r*.png").string() + "' --square 0.025 --out " + out);
  EXPECT_NE(unreadable.exit_code, 0);
  EXPECT_NE(unreadable.output.find("r1.png"), std::string::npos) << unreadable.output;
  const CommandRun nothing = run("calibrate --left '" + (dir / "x*.png").string() + "' --right '" +
                                 (dir / "r*.png").string() + "' --square 0.025 --out " + out);
  EXPECT_NE(nothing.exit_code, 0);
  EXPECT_NE(nothing.output.find("x*.png"), std::string::npos) << nothing.output;
  const CommandRun board = run("calibrate --left a --right b --board 9by6 --square 0.025 --out " + out);
  EXPECT_NE(board.exit_code, 0);
  EXPECT_NE(board.output.find("9by6"), std::string::npos) << board.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CaptureCli, ImportImageGlobsWithATrim) {
  const fs::path dir = temp_dir("cli_import_glob");
  write_sequence(dir, "left_", 0, 5);
  write_sequence(dir, "right_", 1, 4);
  const CommandRun r =
      run("import --left '" + (dir / "left_*.png").string() + "' --right '" + (dir / "right_*.png").string() +
          "' --calibration " + write_calibration(dir, kW, kH).string() + " --fps 100 --out " + (dir / "shot").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 more frames than the other; trimmed to 4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4 frame pairs 64x48 mono8 at 100.000 fps"), std::string::npos) << r.output;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  ASSERT_EQ(shot.frames.size(), 4u);
  EXPECT_EQ(cv::norm(sb::read_stereo_pair(shot, 3).left, frame(0, 3), cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(sb::read_stereo_pair(shot, 3).right, frame(1, 3), cv::NORM_INF), 0);
}

TEST(CaptureCli, ImportTwoVideos) {
  const fs::path dir = temp_dir("cli_import_video");
  for (int cam = 0; cam < 2; ++cam) {
    // FFV1 is lossless: the imported frames equal the written ones.
    cv::VideoWriter v((dir / (cam == 0 ? "left.avi" : "right.avi")).string(),
                      cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 60.0, cv::Size(kW, kH), false);
    if (!v.isOpened()) GTEST_SKIP() << "OpenCV cannot write FFV1 video here";
    for (int i = 0; i < 6; ++i) v.write(frame(cam, i));
  }
  const CommandRun r =
      run("import --left " + (dir / "left.avi").string() + " --right " + (dir / "right.avi").string() +
          " --calibration " + write_calibration(dir, kW, kH).string() + " --out " + (dir / "shot").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("6 frame pairs 64x48 mono8 at 60.000 fps"), std::string::npos) << r.output;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_EQ(shot.info.fps, 60.0);
  EXPECT_EQ(cv::norm(sb::read_stereo_pair(shot, 5).right, frame(1, 5), cv::NORM_INF), 0);
}

TEST(CaptureCli, ImportBadInputIsAClearError) {
  const fs::path dir = temp_dir("cli_import_bad");
  write_sequence(dir, "left_", 0, 3);
  write_sequence(dir, "right_", 1, 3, kW + 8, kH);
  const std::string calibration = write_calibration(dir, kW, kH).string();
  const std::string out = (dir / "shot").string();
  const CommandRun sizes = run("import --left '" + (dir / "left_*.png").string() + "' --right '" +
                               (dir / "right_*.png").string() + "' --calibration " + calibration + " --out " + out);
  EXPECT_NE(sizes.exit_code, 0);
  EXPECT_NE(sizes.output.find("72x48"), std::string::npos) << sizes.output;
  EXPECT_NE(sizes.output.find("64x48"), std::string::npos) << sizes.output;
  const CommandRun missing = run("import --left " + (dir / "none.avi").string() + " --right '" +
                                 (dir / "left_*.png").string() + "' --calibration " + calibration + " --out " + out);
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("none.avi"), std::string::npos) << missing.output;
  { std::ofstream(dir / "left_000001.png") << "garbage"; }
  const CommandRun corrupt = run("import --left '" + (dir / "left_*.png").string() + "' --right '" +
                                 (dir / "left_*.png").string() + "' --calibration " + calibration + " --out " + out);
  EXPECT_NE(corrupt.exit_code, 0);
  EXPECT_NE(corrupt.output.find("left_000001.png"), std::string::npos) << corrupt.output;
  EXPECT_FALSE(fs::exists(out)) << "no shot from bad input";
}

TEST(CaptureCli, CamerasListsTheFakeCamera) {
  const CommandRun r = run("cameras --fake-interface");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Fake_1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Aravis"), std::string::npos) << r.output;
}

const std::string kFakeCameras = "capture --fake-interface --camera Fake_1 --camera Fake_1 --fps 100 ";
const std::string kFakeCapture = kFakeCameras + "--roi 320x240 ";

// Waits (at most 20 s) until `log` contains `text`.
bool wait_for_text(const fs::path& log, const std::string& text) {
  for (int i = 0; i < 400; ++i) {
    if (read_text(log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// Issue 14: capture-bench works in a folder of its own inside --dir and leaves the rest alone.
TEST(CaptureCli, CaptureBenchLeavesItsDirectoryAsItWas) {
  const fs::path dir = temp_dir("cli_capture_bench");
  std::ofstream(dir / "keep") << "x";
  const CommandRun r = run("capture-bench --seconds 0.3 --fps 50 --pairs 2 --dir " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PNG encoder"), std::string::npos) << r.output;
  EXPECT_EQ(read_text(dir / "keep"), "x");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1u) << "the bench's scratch folder is left behind";
  const CommandRun missing = run("capture-bench --seconds 0.3 --dir " + (dir / "no_such").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "no_such"));
}

TEST(CaptureCli, CaptureFramesFromTheFakeCamera) {
  const fs::path dir = temp_dir("cli_capture");
  const CommandRun r = run(kFakeCapture + "--trigger free --frames 15 --out " + (dir / "shot").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pairs: 15 written, 15 complete, 0 dropped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("calibration.yml is a placeholder"), std::string::npos) << r.output;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_EQ(shot.info.frame_count, 15);
  EXPECT_EQ(shot.info.width, 320);
  EXPECT_TRUE(shot.warnings.empty());
}

TEST(CaptureCli, CaptureBadInputIsAClearError) {
  const fs::path dir = temp_dir("cli_capture_bad");
  const std::string out = (dir / "shot").string();
  const CommandRun unknown = run("capture --camera Nope-0 --camera Nope-1 --frames 3 --out " + out);
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("camera 'Nope-0' not found"), std::string::npos) << unknown.output;
  const CommandRun no_length = run(kFakeCapture + "--out " + out);
  EXPECT_NE(no_length.exit_code, 0);
  EXPECT_NE(no_length.output.find("--frames N, --seconds S or --pretrigger S"), std::string::npos) << no_length.output;
  const CommandRun roi = run(kFakeCameras + "--frames 3 --roi 320by240 --out " + out);
  EXPECT_NE(roi.exit_code, 0);
  EXPECT_NE(roi.output.find("320by240"), std::string::npos) << roi.output;
  const CommandRun big = run(kFakeCameras + "--frames 3 --roi 4000x240 --out " + out);
  EXPECT_NE(big.exit_code, 0);
  EXPECT_NE(big.output.find("larger than its sensor"), std::string::npos) << big.output;
  const CommandRun calibration =
      run(kFakeCapture + "--frames 3 --calibration " + write_calibration(dir, 640, 480).string() + " --out " + out);
  EXPECT_NE(calibration.exit_code, 0);
  EXPECT_NE(calibration.output.find("640x480"), std::string::npos) << calibration.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CaptureCli, CtrlCStopsCleanlyWithAValidShot) {
  const fs::path dir = temp_dir("cli_capture_sigint");
  const pid_t pid =
      start({"capture", "--fake-interface", "--camera", "Fake_1", "--camera", "Fake_1", "--roi", "320x240", "--fps",
             "50", "--trigger", "free", "--seconds", "60", "--out", (dir / "shot").string()},
            dir / "log.txt");
  EXPECT_TRUE(wait_for_text(dir / "log.txt", "capturing: camera 0 Fake_1"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ::kill(pid, SIGINT);
  const int code = wait_for_exit(pid, 20);
  const std::string log = read_text(dir / "log.txt");
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("stopped: stop requested"), std::string::npos) << log;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_GT(shot.info.frame_count, 5) << log;
  EXPECT_FALSE(fs::exists(dir / "shot.partial"));
}

TEST(CaptureCli, PretriggerWritesTheLastSecondsOnSigusr1) {
  const fs::path dir = temp_dir("cli_capture_pretrigger");
  const pid_t pid =
      start({"capture", "--fake-interface", "--camera", "Fake_1", "--camera", "Fake_1", "--roi", "320x240", "--fps",
             "50", "--trigger", "free", "--pretrigger", "0.5", "--out", (dir / "shot").string()},
            dir / "log.txt");
  EXPECT_TRUE(wait_for_text(dir / "log.txt", "keeping the last 0.50 s"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pid, SIGUSR1);
  const int code = wait_for_exit(pid, 20);
  const std::string log = read_text(dir / "log.txt");
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("keeping the last 0.50 s"), std::string::npos) << log;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_GE(shot.info.frame_count, 20) << log;
  EXPECT_LE(shot.info.frame_count, 25) << "only the last 0.5 s at 50 fps:\n" << log;
}

}  // namespace
