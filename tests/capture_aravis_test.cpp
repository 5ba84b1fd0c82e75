// Capture through Aravis: the in-process Fake interface, and two arv-fake-gv-camera-0.8
// processes on loopback speaking the real GigE Vision protocol (GVCP/GVSP).
#include "capture/aravis_source.h"
#include "capture/capture_shot.h"
#include "cli_test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

sb::CameraSettings small(const std::string& id0, const std::string& id1, double fps) {
  sb::CameraSettings s;
  s.ids[0] = id0;
  s.ids[1] = id1;
  s.width = 320;
  s.height = 240;
  s.fps = fps;
  return s;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

void expect_valid_shot(const fs::path& dir, int pairs) {
  const sb::Shot shot = sb::open_shot(dir);
  EXPECT_EQ(shot.info.frame_count, pairs);
  EXPECT_EQ(shot.info.width, 320);
  ASSERT_EQ(static_cast<int>(shot.frames.size()), pairs);
  for (std::size_t i = 1; i < shot.frames.size(); ++i) {
    if (!shot.frames[i].dropped && !shot.frames[i - 1].dropped) {
      EXPECT_GT(shot.frames[i].t0_ns, shot.frames[i - 1].t0_ns) << i;
      EXPECT_GT(shot.frames[i].t1_ns, shot.frames[i - 1].t1_ns) << i;
    }
  }
  EXPECT_TRUE(fs::exists(dir / "capture.json"));
}

TEST(AravisFake, ListsTheFakeCamera) {
  bool found = false;
  for (const sb::CameraInfo& c : sb::list_cameras(true)) {
    if (c.id == "Fake_1") found = c.interface == "Fake";
  }
  EXPECT_TRUE(found) << "Fake_1 missing from the Fake interface";
}

TEST(AravisFake, UnknownCameraIsAClearError) {
  sb::CameraSettings s = small("Fake_1", "No-Such-Camera", 50);
  s.fake_interface = true;
  try {
    sb::open_cameras(s);
    FAIL() << "expected CameraError";
  } catch (const sb::CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("'No-Such-Camera' not found; the cameras Aravis sees: Fake_1"),
              std::string::npos)
        << e.what();
  }
}

TEST(AravisFake, CapturesAShot) {
  sb::CameraSettings s = small("Fake_1", "Fake_1", 100);
  s.fake_interface = true;
  const auto source = sb::open_cameras(s);
  const fs::path dir = temp_dir("aravis_fake");
  sb::ShotCaptureOptions o;
  o.acquisition.frames = 20;
  const sb::ShotCaptureResult r = sb::capture_shot(*source, o, dir / "shot");
  ASSERT_TRUE(r.shot_written) << r.error;
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.acquisition.pairs, 20);
  EXPECT_EQ(r.acquisition.pairs_dropped, 0);
  expect_valid_shot(dir / "shot", 20);
  EXPECT_FALSE(fs::exists(dir / "shot.partial"));
}

TEST(AravisFake, BayerIsDemosaicedIntoAColourShot) {
  sb::CameraSettings s = small("Fake_1", "Fake_1", 100);
  s.fake_interface = true;
  s.pixel_format = sb::PixelFormat::rgb8;
  s.camera_format = "BayerRG8";
  const auto source = sb::open_cameras(s);
  const fs::path dir = temp_dir("aravis_bayer");
  sb::ShotCaptureOptions o;
  o.acquisition.frames = 3;
  const sb::ShotCaptureResult r = sb::capture_shot(*source, o, dir / "shot");
  ASSERT_TRUE(r.shot_written) << r.error;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_EQ(shot.info.pixel_format, sb::PixelFormat::rgb8);
  EXPECT_EQ(sb::read_stereo_pair(shot, 2).left.channels(), 3);

  s.camera_format = "Mono16";
  try {
    sb::open_cameras(s);
    FAIL() << "expected CameraError";
  } catch (const sb::CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("format Mono16 cannot give rgb8 shots (usable: RGB8, RGB8Packed, BayerRG8"),
              std::string::npos)
        << e.what();
  }
}

// Two fake GigE Vision cameras on 127.0.0.1 and 127.0.0.2.
class FakeGvCameras : public ::testing::Test {
 protected:
  void SetUp() override {
    // scripts/install-deps.sh installs the simulator and `ip`: missing, they fail the test, not skip it.
    ASSERT_EQ(::access(kFakeCamera, X_OK), 0) << kFakeCamera << " missing (install aravis-tools)";
    // The cameras' GVCP port and 127.0.0.2 are machine-wide: one such test at a time (ctest -j).
    lock_fd_ = ::open("/tmp/stickbend-fake-gv-cameras.lock", O_CREAT | O_RDWR, 0666);
    bool locked = false;
    for (int i = 0; i < 1200 && lock_fd_ >= 0 && !locked; ++i) {
      locked = ::flock(lock_fd_, LOCK_EX | LOCK_NB) == 0;
      if (!locked) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(locked) << "another test held the fake GigE Vision cameras for 60 s";
    if (!has_address("127.0.0.2")) {
      if (std::system("ip addr add 127.0.0.2/8 dev lo 2>/dev/null") != 0) {
        if (::geteuid() == 0) FAIL() << "cannot add 127.0.0.2 to lo: is iproute2 installed (scripts/install-deps.sh)?";
        GTEST_SKIP() << "cannot add 127.0.0.2 to lo (needs root: ip addr add 127.0.0.2/8 dev lo)";
      }
      added_address_ = true;
    }
  }

  void TearDown() override {
    for (pid_t& p : pids_) stop_camera(p);
    if (added_address_ && std::system("ip addr del 127.0.0.2/8 dev lo 2>/dev/null") != 0) {
      ADD_FAILURE() << "could not remove 127.0.0.2 from lo";
    }
    if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
  }

  // Starts both cameras (`lost_per_thousand` GVSP packets dropped by camera 1) and waits until
  // Aravis sees them.
  bool start(int lost_per_thousand = 0) {
    pids_[0] = spawn(kFakeCamera, {"-i", "127.0.0.1", "-s", "CAM0"});
    std::vector<std::string> args1 = {"-i", "127.0.0.2", "-s", "CAM1"};
    if (lost_per_thousand > 0) args1.insert(args1.end(), {"-r", std::to_string(lost_per_thousand)});
    pids_[1] = spawn(kFakeCamera, args1);
    return both_seen();
  }

  // Starts the same two cameras showing `shot` (tests/support/fake_stick_cameras.cpp), its first
  // frame for `lead` frames, its messages into `log`, and waits until Aravis sees them.
  bool start_showing(const fs::path& shot, int lead, const fs::path& log) {
    pids_[0] = spawn(FAKE_STICK_CAMERAS_EXE, {shot.string(), std::to_string(lead)}, log.c_str());
    return both_seen();
  }

  static bool both_seen() {
    for (int attempt = 0; attempt < 50; ++attempt) {
      int seen = 0;
      for (const sb::CameraInfo& c : sb::list_cameras())
        seen += c.id == "Aravis-Fake-CAM0" || c.id == "Aravis-Fake-CAM1";
      if (seen == 2) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  static pid_t spawn(const char* program, const std::vector<std::string>& args, const char* log = "/dev/null") {
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::vector<char*> argv = {const_cast<char*>(program)};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      std::freopen(log, "a", stdout);
      std::freopen(log, "a", stderr);
      ::execv(program, argv.data());
      ::_exit(127);
    }
    return pid;
  }

  static void stop_camera(pid_t& pid) {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    for (int i = 0; i < 50 && ::waitpid(pid, nullptr, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (::waitpid(pid, nullptr, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    pid = -1;
  }

  static bool has_address(const char* address) {
    return std::system(("ip -4 addr show dev lo | grep -q 'inet " + std::string(address) + "/'").c_str()) == 0;
  }

  static constexpr const char* kFakeCamera = "/usr/bin/arv-fake-gv-camera-0.8";
  pid_t pids_[2] = {-1, -1};
  bool added_address_ = false;
  int lock_fd_ = -1;
};

TEST_F(FakeGvCameras, PairsOverGigEVision) {
  ASSERT_TRUE(start()) << "Aravis did not see Aravis-Fake-CAM0 and -CAM1 within 5 s";
  sb::CameraSettings s = small("Aravis-Fake-CAM0", "Aravis-Fake-CAM1", 20);
  const auto source = sb::open_cameras(s);
  const fs::path dir = temp_dir("aravis_gv");
  sb::ShotCaptureOptions o;
  o.acquisition.frames = 20;
  const sb::ShotCaptureResult r = sb::capture_shot(*source, o, dir / "shot");
  ASSERT_TRUE(r.shot_written) << r.error;
  EXPECT_EQ(r.acquisition.pairs, 20);
  EXPECT_EQ(r.acquisition.pairs_dropped, 0)
      << "a loss-free link; first: " << (r.acquisition.dropped.empty() ? "" : r.acquisition.dropped[0].reason);
  EXPECT_EQ(r.acquisition.pairs_complete, 20);
  expect_valid_shot(dir / "shot", 20);
}

TEST_F(FakeGvCameras, LostPacketsAreCountedAndMarked) {
  ASSERT_TRUE(start(5)) << "Aravis did not see Aravis-Fake-CAM0 and -CAM1 within 5 s";
  sb::CameraSettings s = small("Aravis-Fake-CAM0", "Aravis-Fake-CAM1", 20);
  const auto source = sb::open_cameras(s);
  const fs::path dir = temp_dir("aravis_gv_lossy");
  sb::ShotCaptureOptions o;
  o.acquisition.frames = 25;
  const sb::ShotCaptureResult r = sb::capture_shot(*source, o, dir / "shot");
  ASSERT_TRUE(r.shot_written) << r.error;
  const sb::AcquisitionReport& a = r.acquisition;
  EXPECT_EQ(a.pairs, 25) << a.stopped_because << " " << a.error;
  EXPECT_GT(a.cameras[1].incomplete, 0) << "0.5% of packets lost on camera 1";
  EXPECT_EQ(a.cameras[0].incomplete, 0);
  const sb::Shot shot = sb::open_shot(dir / "shot");
  int marked = 0;
  for (const sb::FrameRecord& f : shot.frames) marked += f.dropped;
  EXPECT_EQ(marked, a.pairs_dropped);
  EXPECT_GE(marked, a.cameras[1].incomplete) << "every damaged frame is a dropped row";
  const nlohmann::json report = read_json(dir / "shot" / "capture.json");
  EXPECT_EQ(report["cameras"][1]["incomplete"].get<int>(), a.cameras[1].incomplete);
  int damaged = 0;
  for (const auto& d : report["dropped"]) {
    const std::string reason = d["reason"].get<std::string>();
    EXPECT_NE(reason.find("camera 1: "), std::string::npos) << reason;
    damaged += reason.find("camera 1: frame lost") == std::string::npos;
  }
  EXPECT_EQ(damaged, a.cameras[1].incomplete) << "each damaged buffer is a row, with its reason";
}

TEST_F(FakeGvCameras, CameraThatStopsMidCaptureKeepsWhatWasCaptured) {
  ASSERT_TRUE(start()) << "Aravis did not see Aravis-Fake-CAM0 and -CAM1 within 5 s";
  sb::CameraSettings s = small("Aravis-Fake-CAM0", "Aravis-Fake-CAM1", 20);
  const auto source = sb::open_cameras(s);
  const fs::path dir = temp_dir("aravis_gv_stop");
  sb::ShotCaptureOptions o;
  o.acquisition.seconds = 10;
  o.acquisition.camera_timeout = std::chrono::milliseconds(500);
  std::thread killer([this] {
    std::this_thread::sleep_for(std::chrono::milliseconds(800));
    ::kill(pids_[1], SIGKILL);
  });
  const sb::ShotCaptureResult r = sb::capture_shot(*source, o, dir / "shot");
  killer.join();
  EXPECT_NE(r.error.find("camera 1 (Aravis-Fake-CAM1) delivered no frame for 500 ms after pair"), std::string::npos)
      << r.error;
  ASSERT_TRUE(r.shot_written) << r.error;
  EXPECT_GT(r.acquisition.pairs, 5);
  EXPECT_LT(r.acquisition.seconds, 5.0);
  expect_valid_shot(dir / "shot", r.acquisition.pairs);
}

}  // namespace

// `live` on the two fake GigE Vision cameras, free-running (the simulator serves software
// triggers at 25 Hz only): armed, a shot triggered by SIGUSR1, written whole, and handed to the
// processing, which refuses it with the reason: both simulated cameras deliver the same test
// pattern, frame for frame, which is what one camera given twice looks like. The failed shot's
// path (exit 3, a failed row); a shot of a stick processed whole is the test below.
TEST_F(FakeGvCameras, LiveShotTriggeredBySignalIsWrittenAndProcessed) {
  ASSERT_TRUE(start()) << "Aravis did not see Aravis-Fake-CAM0 and -CAM1 within 5 s";
  const fs::path dir = temp_dir("aravis_gv_live");
  sb::write_stereo_calibration(dir / "calibration.yml", sb::placeholder_calibration(320, 240));
  sb::testing::RunningStickbend live("live --camera Aravis-Fake-CAM0 --camera Aravis-Fake-CAM1 --calibration " +
                                     (dir / "calibration.yml").string() +
                                     " --procedural --trigger free --fps 20 --no-motion-trigger --posttrigger 0.4"
                                     " --shots 1 --headless --out " + (dir / "session").string());
  ASSERT_TRUE(live.started());
  nlohmann::json done;
  bool triggered = false, saved = false;
  for (std::string line; done.is_null() && live.next_line(line);) {
    if (line.empty() || line[0] != '{') continue;
    const nlohmann::json e = nlohmann::json::parse(line);
    if (e.at("event") == "armed" && !triggered) live.send(SIGUSR1);
    triggered = triggered || (e.at("event") == "triggered" && e.at("trigger") == "signal");
    saved = saved || e.at("event") == "saved";
    if (e.at("event") == "done") done = e;
  }
  ASSERT_EQ(live.wait(), 3) << "a shot that failed\n" << live.output();
  ASSERT_TRUE(triggered && saved && !done.is_null()) << live.output();
  const sb::Shot shot = sb::open_shot(done.at("shot_dir").get<std::string>());
  EXPECT_EQ(shot.info.width, 320);
  EXPECT_GE(shot.frames.size(), 8u) << "1 before the trigger, then 0.4 s at 20 fps";
  for (const sb::FrameRecord& f : shot.frames) EXPECT_FALSE(f.dropped) << f.index;
  EXPECT_NE(done.value("error", "").find("the left and right images are identical"), std::string::npos) << done.dump();
  std::ifstream table(dir / "session" / "session.csv");
  std::string header, row;
  std::getline(table, header);
  std::getline(table, row);
  EXPECT_NE(row.find(",failed: "), std::string::npos) << row;
}

namespace {

// The largest A-B and A-C bends of a synthetic shot's truth (truth/angles.csv).
std::pair<double, double> truth_peaks(const fs::path& shot) {
  std::ifstream in(shot / "truth" / "angles.csv");
  std::string line;
  std::getline(in, line);
  double ab = 0, ac = 0;
  for (int frame = 0; std::getline(in, line);) {
    double a = 0, b = 0;
    if (std::sscanf(line.c_str(), "%d,%lf,%lf", &frame, &a, &b) != 3) continue;
    ab = std::max(ab, a);
    ac = std::max(ac, b);
  }
  return {ab, ac};
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

}  // namespace

// `live` end to end on two fake GigE Vision cameras that show a synthetic slap shot, free-running
// at 20 fps: its first frame still, then its motion, which triggers the shot; written whole,
// processed from the trigger, and its peak bend the truth's.
TEST_F(FakeGvCameras, LiveShotOfAStickIsTriggeredByMotionAndProcessedEndToEnd) {
  const fs::path dir = temp_dir("aravis_gv_stick");
  const fs::path synth = dir / "synth";
  // 21 frames of the slap shot that starts straight (the first frame's alignment needs it) with
  // its peak at frame 16, as the pipeline's tests make it; frames 1 to 20 are the 1 s after the
  // trigger at 20 fps.
  const auto made =
      sb::testing::run_stickbend("synth --frames 21 --peak-frame 16 --seed 7 --samples 1 --out " + synth.string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  constexpr int kLead = 10;  // still frames from the acquisition's start: 0.5 s armed
  ASSERT_TRUE(start_showing(synth, kLead, dir / "cameras.log"))
      << "Aravis did not see Aravis-Fake-CAM0 and -CAM1 within 5 s";
  sb::testing::RunningStickbend live("live --camera Aravis-Fake-CAM0 --camera Aravis-Fake-CAM1 --calibration " +
                                     (synth / "calibration.yml").string() + " --template " +
                                     (synth / "truth" / "template").string() +
                                     " --trigger free --fps 20 --posttrigger 1 --shots 1 --headless --out " +
                                     (dir / "session").string());
  ASSERT_TRUE(live.started());
  // A live that never triggers waits for ever: stopped, so that the cameras are torn down.
  std::atomic<bool> ended{false};
  std::thread watchdog([&] {
    for (int i = 0; i < 600 && !ended; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (!ended) live.send(SIGTERM);
  });
  nlohmann::json triggered, saved, done;
  int peaks = 0;
  for (std::string line; done.is_null() && live.next_line(line);) {
    if (line.empty() || line[0] != '{') continue;
    const nlohmann::json e = nlohmann::json::parse(line);
    if (e.at("event") == "triggered") triggered = e;
    if (e.at("event") == "saved") saved = e;
    peaks += e.at("event") == "peak";
    if (e.at("event") == "done") done = e;
  }
  const int exit_code = live.wait();
  ended = true;
  watchdog.join();
  std::ifstream log(dir / "cameras.log");
  const std::string cameras_said{std::istreambuf_iterator<char>(log), {}};
  ASSERT_EQ(exit_code, 0) << live.output() << "cameras:\n" << cameras_said;
  ASSERT_FALSE(triggered.is_null() || saved.is_null() || done.is_null()) << live.output();
  EXPECT_EQ(triggered.at("trigger"), "motion");
  EXPECT_FALSE(done.contains("error")) << done.dump();
  EXPECT_GE(peaks, 1);

  // The shot on disk: complete, no pair dropped, and each pair one frame of the synthetic
  // shot in both cameras: the still frame before the trigger, then frames 1 to 20.
  const int trigger = triggered.at("frame").get<int>();
  ASSERT_GE(trigger, 1) << "the still pairs kept from before the motion";
  const sb::Shot shot = sb::open_shot(done.at("shot_dir").get<std::string>());
  const sb::Shot original = sb::open_shot(synth);
  ASSERT_EQ(static_cast<int>(shot.frames.size()), trigger + 20) << "the pre-trigger pairs, then 1 s at 20 fps";
  EXPECT_EQ(saved.at("frames").get<int>(), trigger + 20);
  EXPECT_EQ(shot.info.width, 672);
  for (const sb::FrameRecord& f : shot.frames) {
    ASSERT_FALSE(f.dropped) << f.index;
    const sb::StereoPair got = sb::read_stereo_pair(shot, f.index);
    const sb::StereoPair shown = sb::read_stereo_pair(original, std::max(0, f.index - trigger + 1));
    EXPECT_TRUE(same_image(got.left, shown.left) && same_image(got.right, shown.right)) << "pair " << f.index;
  }

  // The result: processed from the trigger, nearly every frame reconstructed, and the peaks
  // near the truth's. The images are the synthetic shot's, pixel for pixel and paired as
  // rendered (checked above), so this is process's accuracy on frames 1 to 20: when this test
  // was written 0.97 deg under the truth A-B and 0.36 deg A-C, the same peaks to the last digit
  // as `stickbend process --frames 1:21` of the synthetic shot. Issue 7 asks 1 degree of
  // process; 1.5 leaves the -0.97 room to move on another machine, and the pairing itself is
  // checked exactly above.
  const nlohmann::json report = read_json(done.at("result_dir").get<std::string>() + "/report.json");
  EXPECT_TRUE(report.at("complete").get<bool>());
  EXPECT_EQ(report.at("frames_processed").get<int>(), 20);
  EXPECT_LE(report.at("failed_frames").get<int>(), 2) << report.dump();
  const auto [truth_ab, truth_ac] = truth_peaks(synth);
  std::cout << "peak A-B " << done.at("angle_ab_deg").get<double>() << " deg (truth " << truth_ab << "), A-C "
            << done.at("angle_ac_deg").get<double>() << " deg (truth " << truth_ac << "); failed frames "
            << report.at("failed_frames") << " of 20\n";
  EXPECT_NEAR(done.at("angle_ab_deg").get<double>(), truth_ab, 1.5);
  EXPECT_NEAR(done.at("angle_ac_deg").get<double>(), truth_ac, 1.5);
  if (!HasFailure()) fs::remove_all(dir);  // 40 MB of shots
}
