// The acquisition core without cameras: ring, pairing, writer thread, faults.
#include "capture/acquisition.h"
#include "capture/capture_shot.h"
#include "capture_test_source.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <unistd.h>

namespace {

using sb::test::ScriptedCamera;
using sb::test::ScriptedSource;

struct Row {
  std::int64_t t0 = 0, t1 = 0;
  bool dropped = false;
  int left = -1, right = -1;  // the sequence number (mod 256) each image shows; -1: no image
};

// Records what the capture would write; optionally slow, optionally failing.
struct Recorder {
  std::vector<Row> rows;
  std::chrono::microseconds delay{0};
  int fail_at = -1;

  sb::PairWriter writer() {
    return [this](const sb::StereoPair& p, std::int64_t t0, std::int64_t t1, bool dropped) {
      if (static_cast<int>(rows.size()) == fail_at) throw std::runtime_error("disk full");
      if (delay.count() > 0) std::this_thread::sleep_for(delay);
      rows.push_back({t0, t1, dropped, p.left.empty() ? -1 : p.left.at<std::uint8_t>(0, 0),
                      p.right.empty() ? -1 : p.right.at<std::uint8_t>(0, 0)});
    };
  }
};

sb::AcquisitionOptions frames(int n) {
  sb::AcquisitionOptions o;
  o.frames = n;
  o.camera_timeout = std::chrono::milliseconds(500);
  return o;
}

TEST(Acquisition, PairsEveryFrameInOrderWithMonotonicTimestamps) {
  ScriptedSource source(500);
  Recorder rec;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, frames(60), rec.writer());
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.stopped_because, "frame count reached");
  ASSERT_EQ(r.pairs, 60);
  ASSERT_EQ(rec.rows.size(), 60u);
  EXPECT_EQ(r.pairs_complete, 60);
  EXPECT_EQ(r.pairs_dropped, 0);
  for (int i = 0; i < 60; ++i) {
    const Row& row = rec.rows[static_cast<std::size_t>(i)];
    EXPECT_FALSE(row.dropped) << i;
    EXPECT_EQ(row.left, i % 256) << i;
    EXPECT_EQ(row.right, i % 256) << i;
    EXPECT_EQ(row.t0, row.t1) << i;
    if (i > 0) {
      EXPECT_GT(row.t0, rec.rows[static_cast<std::size_t>(i - 1)].t0) << i;
    }
  }
  for (const sb::CameraCounts& c : r.cameras) {
    EXPECT_EQ(c.received, 60);
    EXPECT_EQ(c.lost + c.incomplete + c.overflow, 0);
  }
}

TEST(Acquisition, LostDamagedAndLateFramesAreMarkedNotSkipped) {
  ScriptedCamera cam0, cam1;
  cam1.lost = {10, 11};
  cam0.incomplete = {20};
  cam1.late = {30};
  ScriptedSource source(500, cam0, cam1);
  Recorder rec;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, frames(40), rec.writer());
  EXPECT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(rec.rows.size(), 40u) << "every index is a row, dropped or not";
  EXPECT_EQ(r.cameras[1].lost, 2);
  EXPECT_EQ(r.cameras[0].incomplete, 1);
  EXPECT_EQ(r.pairs_dropped, 4);
  EXPECT_EQ(r.pairs_complete, 36);
  EXPECT_EQ(r.unpaired, 4) << "10, 11 (one camera), 20 (one camera), 30 (late)";
  ASSERT_EQ(r.dropped.size(), 4u);
  EXPECT_EQ(r.dropped[0].index, 10);
  EXPECT_NE(r.dropped[0].reason.find("camera 1: frame lost"), std::string::npos) << r.dropped[0].reason;
  EXPECT_EQ(r.dropped[2].index, 20);
  EXPECT_NE(r.dropped[2].reason.find("missing packets"), std::string::npos) << r.dropped[2].reason;
  EXPECT_EQ(r.dropped[3].index, 30);
  EXPECT_NE(r.dropped[3].reason.find("timestamps differ"), std::string::npos) << r.dropped[3].reason;
  for (int i : {10, 11, 20, 30}) EXPECT_TRUE(rec.rows[static_cast<std::size_t>(i)].dropped) << i;
  EXPECT_EQ(rec.rows[10].left, 10) << "the image that did arrive is kept";
  EXPECT_EQ(rec.rows[10].right, -1);
  EXPECT_EQ(rec.rows[20].left, -1);
  EXPECT_FALSE(rec.rows[12].dropped);
  EXPECT_EQ(rec.rows[12].right, 12) << "pairing resumes after the gap";
}

// Seen on Aravis's fake camera with lost packets (the clean-clone CI of 2d7dc78): camera 1 lost
// the last pair's frame, its next frame was past the end, and the capture ended a pair short
// ("time reached", 24 of 25). The last pair is a row, marked, like any other lost frame.
TEST(Acquisition, TheLastPairsLostFrameIsAMarkedRow) {
  ScriptedCamera cam0, cam1;
  cam1.lost = {24};
  ScriptedSource source(500, cam0, cam1);
  Recorder rec;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, frames(25), rec.writer());
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.stopped_because, "frame count reached");
  ASSERT_EQ(rec.rows.size(), 25u);
  EXPECT_EQ(r.pairs, 25);
  EXPECT_EQ(r.cameras[1].lost, 1);
  ASSERT_EQ(r.dropped.size(), 1u);
  EXPECT_EQ(r.dropped[0].index, 24);
  EXPECT_NE(r.dropped[0].reason.find("camera 1: frame lost"), std::string::npos) << r.dropped[0].reason;
  EXPECT_EQ(rec.rows[24].left, 24) << "the image that did arrive is kept";
  EXPECT_EQ(rec.rows[24].right, -1);
}

// Aravis's fake camera with lost packets once delivered a damaged buffer whose counter was 118
// ahead: taken at its word, it ended that camera's capture early. Its pair is marked lost instead.
TEST(Acquisition, DamagedBufferWithAGarbledCounterIsNotPlaced) {
  ScriptedCamera cam0, cam1;
  cam0.incomplete = {0};
  cam1.garbled = {15};
  ScriptedSource source(500, cam0, cam1);
  Recorder rec;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, frames(30), rec.writer());
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.stopped_because, "frame count reached");
  ASSERT_EQ(rec.rows.size(), 30u);
  EXPECT_EQ(r.cameras[1].unplaced, 1);
  EXPECT_EQ(r.cameras[1].lost, 1);
  EXPECT_EQ(r.cameras[0].unplaced, 1) << "a damaged first frame cannot set the count's origin";
  ASSERT_EQ(r.dropped.size(), 2u);
  EXPECT_EQ(r.dropped[0].index, 0);
  EXPECT_NE(r.dropped[0].reason.find("camera 0: frame lost"), std::string::npos) << r.dropped[0].reason;
  EXPECT_EQ(r.dropped[1].index, 15);
  EXPECT_NE(r.dropped[1].reason.find("camera 1: frame lost"), std::string::npos) << r.dropped[1].reason;
  EXPECT_EQ(rec.rows[16].left, 16);
  EXPECT_EQ(rec.rows[16].right, 16) << "pairing goes on after the garbled buffer";
}

// The writer takes 3x a frame period: nothing is lost while the ring absorbs the backlog,
// then the frames that find it full are counted and marked, and acquisition never waited.
TEST(Acquisition, SlowWriterLosesNothingUntilTheRingIsFull) {
  ScriptedSource source(500);
  Recorder rec;
  rec.delay = std::chrono::microseconds(6000);
  sb::AcquisitionOptions o = frames(120);
  o.ring_pairs = 24;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, o, rec.writer());
  EXPECT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.pairs, 120);
  ASSERT_FALSE(r.dropped.empty()) << "a 24-pair ring cannot absorb this writer";
  EXPECT_GE(r.dropped.front().index, 24) << "the first 24 pairs fit the ring";
  for (int i = 0; i < r.dropped.front().index; ++i) EXPECT_FALSE(rec.rows[static_cast<std::size_t>(i)].dropped);
  for (const sb::DroppedPair& d : r.dropped) EXPECT_NE(d.reason.find("ring full"), std::string::npos) << d.reason;
  EXPECT_GT(r.cameras[0].overflow, 0);
  EXPECT_EQ(r.ring_high_water, 24);
  EXPECT_EQ(r.cameras[0].received, 120) << "acquisition kept up although the writer did not";
  EXPECT_LT(r.seconds, 0.5) << "acquisition paced by the cameras (0.24 s), not the writer";
  EXPECT_EQ(r.pairs_complete + r.pairs_dropped, 120);

  ScriptedSource control(500);
  Recorder fast;
  const sb::AcquisitionReport rc = sb::acquire_pairs(control, o, fast.writer());
  EXPECT_EQ(rc.pairs_dropped, 0) << "the same ring with a writer that keeps up";
}

TEST(Acquisition, CameraThatStopsEndsWithAnErrorAndKeepsWhatWasCaptured) {
  ScriptedCamera cam1;
  cam1.stop_after = 30;
  ScriptedSource source(500, {}, cam1);
  Recorder rec;
  sb::AcquisitionOptions o = frames(0);
  o.camera_timeout = std::chrono::milliseconds(200);
  const sb::AcquisitionReport r = sb::acquire_pairs(source, o, rec.writer());
  EXPECT_NE(r.error.find("camera 1 (scripted1) delivered no frame for 200 ms after pair 29"), std::string::npos)
      << r.error;
  EXPECT_EQ(r.pairs, 30);
  EXPECT_EQ(r.pairs_complete, 30);
  EXPECT_EQ(r.stopped_because, "error");
}

TEST(Acquisition, StopRequestEndsCleanly) {
  ScriptedSource source(500);
  Recorder rec;
  std::atomic<bool> stop{false};
  sb::AcquisitionOptions o = frames(0);
  o.stop = &stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    stop = true;
  });
  const sb::AcquisitionReport r = sb::acquire_pairs(source, o, rec.writer());
  stopper.join();
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.stopped_because, "stop requested");
  EXPECT_GT(r.pairs, 20);
  EXPECT_EQ(r.pairs_dropped, 0);
  EXPECT_EQ(static_cast<int>(rec.rows.size()), r.pairs);
}

TEST(Acquisition, PretriggerKeepsTheLastSecondsOnly) {
  ScriptedSource source(200);
  Recorder rec;
  std::atomic<bool> stop{false};
  sb::AcquisitionOptions o = frames(0);
  o.pretrigger_s = 0.1;  // 20 pairs
  o.stop = &stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    stop = true;
  });
  const sb::AcquisitionReport r = sb::acquire_pairs(source, o, rec.writer());
  stopper.join();
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.ring_pairs, 20);
  ASSERT_GE(r.pairs, 19);
  EXPECT_LE(r.pairs, 20);
  EXPECT_EQ(r.pairs_dropped, 0);
  EXPECT_GE(rec.rows.front().left, 50) << "the oldest frames gave way";
  for (std::size_t i = 1; i < rec.rows.size(); ++i) EXPECT_EQ(rec.rows[i].left, (rec.rows[i - 1].left + 1) % 256);
}

TEST(Acquisition, WriteFailureStopsAndReportsWithEarlierPairsKept) {
  ScriptedSource source(500);
  Recorder rec;
  rec.fail_at = 10;
  const sb::AcquisitionReport r = sb::acquire_pairs(source, frames(50), rec.writer());
  EXPECT_NE(r.error.find("writing pair 10: disk full"), std::string::npos) << r.error;
  EXPECT_EQ(r.pairs, 10);
  EXPECT_EQ(rec.rows.size(), 10u);
}

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(CaptureShot, WritesAValidShotWithTheLossesMarked) {
  ScriptedCamera cam1;
  cam1.lost = {5};
  cam1.incomplete = {9};
  ScriptedSource source(500, {}, cam1);
  const fs::path dir = temp_dir("capture_shot");
  sb::ShotCaptureOptions o;
  o.acquisition = frames(20);
  o.settings = {{"cameras", {"a", "b"}}};
  const sb::ShotCaptureResult r = sb::capture_shot(source, o, dir / "shot");
  ASSERT_TRUE(r.shot_written) << r.error;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  ASSERT_EQ(shot.frames.size(), 20u);
  for (const sb::FrameRecord& f : shot.frames) EXPECT_EQ(f.dropped, f.index == 5 || f.index == 9) << f.index;
  EXPECT_TRUE(shot.warnings.empty()) << "dropped frames are not missing frames";
  EXPECT_EQ(shot.info.extra["capture"]["cameras"][1], "b");
  EXPECT_EQ(shot.info.extra["calibration_placeholder"], true);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir / "shot" / "capture.json"));
  EXPECT_EQ(report["pairs_dropped"], 2);
  EXPECT_EQ(report["cameras"][1]["lost"], 1);
  EXPECT_EQ(report["dropped"][1]["index"], 9);
  EXPECT_FALSE(fs::exists(dir / "shot" / "reserve.tmp"));
  EXPECT_EQ(sb::read_stereo_pair(shot, 7).right.at<std::uint8_t>(0, 0), 7);
}

// A disk that fills up mid-capture: the error says so, and the pairs written before it form a
// valid shot (capture_shot keeps room for the metadata).
TEST(CaptureShot, FullDiskKeepsWhatWasWritten) {
  const fs::path mount = temp_dir("capture_full_disk");
  if (std::system(("mount -t tmpfs -o size=256k tmpfs " + mount.string() + " 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs (needs root)";
  }
  struct Unmount {
    fs::path m;
    ~Unmount() { EXPECT_EQ(std::system(("umount " + m.string()).c_str()), 0); }
  } unmount{mount};
  for (const bool spool : {true, false}) {
    SCOPED_TRACE(spool ? "spooled" : "PNG while capturing");
    fs::remove_all(mount / "shot");
    ScriptedSource source(1000, {}, {}, 64, 48, /*noisy=*/true);
    sb::ShotCaptureOptions o;
    o.acquisition = frames(200);
    o.spool = spool;
    const sb::ShotCaptureResult r = sb::capture_shot(source, o, mount / "shot");
    EXPECT_NE(r.error.find("disk full"), std::string::npos) << r.error;
    ASSERT_TRUE(r.shot_written) << r.error;
    const sb::Shot shot = sb::open_shot(mount / "shot");
    EXPECT_EQ(shot.info.frame_count, r.acquisition.pairs);
    EXPECT_GT(r.acquisition.pairs, 5);
    EXPECT_LT(r.acquisition.pairs, 200);
    EXPECT_TRUE(shot.warnings.empty());
    for (int i = 0; i < shot.info.frame_count; ++i) {
      const sb::StereoPair p = sb::read_stereo_pair(shot, i);  // throws for a corrupt image
      EXPECT_EQ(p.left.at<std::uint8_t>(0, 0), i % 256);
    }
  }
}

}  // namespace
