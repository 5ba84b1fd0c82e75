// `stickbend live` as a coach's script runs it: a synthetic shot replayed headless through the
// armed loop (motion trigger, the shot written beside the processing, the events and the files
// they name), killed while processing and resumed by `process`, and bad input refused before
// the cameras are armed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "capture/shot.h"
#include "cli_test_support.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_stickbend;

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("live_" + std::to_string(::getpid())); }

class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(scratch()); }
};
const auto* cleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

// A slap shot of seed 7 at one sample a pixel, as the pipeline tests use it.
fs::path make_shot(const std::string& name, int frames, int peak_frame) {
  const fs::path dir = scratch() / name;
  if (fs::exists(dir / "shot.json")) return dir;
  synth::SynthOptions o;
  o.frames = frames;
  o.peak_frame = peak_frame;
  o.seed = 7;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, dir);
  return dir;
}

std::vector<json> events_of(const std::string& output) {
  std::vector<json> events;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '{') continue;
    events.push_back(json::parse(line));
  }
  return events;
}

std::vector<json> of_kind(const std::vector<json>& events, const std::string& kind) {
  std::vector<json> out;
  for (const json& e : events)
    if (e.at("event") == kind) out.push_back(e);
  return out;
}

json read_json(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

bool same_image(const fs::path& a, const fs::path& b) {
  const cv::Mat x = cv::imread(a.string(), cv::IMREAD_UNCHANGED), y = cv::imread(b.string(), cv::IMREAD_UNCHANGED);
  return !x.empty() && x.size() == y.size() && x.type() == y.type() && cv::norm(x, y, cv::NORM_INF) == 0;
}

// The bend rises over the 10 frames (its peak would be at 16): the peak comes with done.
TEST(LiveReplay, HeadlessRunWritesTheShotAndItsResultAndReportsEachEvent) {
  const fs::path shot = make_shot("rising", 10, 16);
  const fs::path session = scratch() / "session_rising";
  const auto run = run_stickbend("live --replay " + shot.string() + " --out " + session.string() +
                                     " --headless --replay-lead 0.1",
                                 "timeout 90 ");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::vector<json> events = events_of(run.output);
  ASSERT_FALSE(events.empty()) << run.output;
  EXPECT_EQ(events.front().at("event"), "armed");
  const auto triggered = of_kind(events, "triggered"), frames = of_kind(events, "frame"), peaks = of_kind(events, "peak"),
             done = of_kind(events, "done"), saved = of_kind(events, "saved");
  ASSERT_EQ(triggered.size(), 1u) << run.output;
  ASSERT_EQ(done.size(), 1u) << run.output;
  ASSERT_EQ(peaks.size(), 1u) << run.output;
  ASSERT_EQ(saved.size(), 1u) << run.output;
  EXPECT_EQ(triggered[0].at("trigger"), "motion");
  // The lead-in holds frame 0 still; the trigger is its first moving frame, frame 1.
  const int trigger = triggered[0].at("frame").get<int>();
  ASSERT_GE(trigger, 1);
  const int shot_frames = saved[0].at("frames").get<int>();
  EXPECT_EQ(shot_frames, trigger + 9) << "the pre-trigger frames, then frames 1 to 9 of the replay";
  EXPECT_EQ(static_cast<int>(frames.size()), shot_frames - trigger) << "processed from the trigger on";

  // The shot on disk: complete, and frame for frame the replayed images.
  const Shot live_shot = open_shot(session / "0001" / "shot");
  ASSERT_EQ(static_cast<int>(live_shot.frames.size()), shot_frames);
  for (int k = 0; k < shot_frames; ++k) {
    const int original = std::max(0, k - trigger + 1);
    for (int c = 0; c < 2; ++c)
      EXPECT_TRUE(same_image(live_shot.image_path(c, k), shot / ("cam" + std::to_string(c)) / frame_file_name(original)))
          << "camera " << c << " frame " << k;
  }
  // The result: complete, its maxima the ones done and peak carry.
  const json report = read_json(session / "0001" / "result" / "report.json");
  EXPECT_TRUE(report.at("complete").get<bool>());
  EXPECT_EQ(report.at("frame_range"), json::array({trigger, shot_frames}));
  EXPECT_EQ(report.at("failed_frames").get<int>(), 0);
  EXPECT_DOUBLE_EQ(done[0].at("angle_ab_deg").get<double>(), report.at("max_angle_ab_deg").get<double>());
  EXPECT_DOUBLE_EQ(done[0].at("angle_ac_deg").get<double>(), report.at("max_angle_ac_deg").get<double>());
  EXPECT_DOUBLE_EQ(peaks[0].at("angle_ab_deg").get<double>(), report.at("max_angle_ab_deg").get<double>());
  EXPECT_GT(report.at("max_angle_ab_deg").get<double>(), 2.0) << "a rising bend";
  const double peak_latency = peaks[0].at("latency_s").get<double>(), done_latency = done[0].at("latency_s").get<double>();
  EXPECT_GT(peak_latency, 0);
  EXPECT_LE(peak_latency, done_latency);
  EXPECT_EQ(fs::path(done[0].at("shot_dir").get<std::string>()), session / "0001" / "shot");
  EXPECT_EQ(fs::path(done[0].at("result_dir").get<std::string>()), session / "0001" / "result");
  // The session table.
  std::ifstream table(session / "session.csv");
  std::string header, row;
  std::getline(table, header);
  std::getline(table, row);
  EXPECT_EQ(row.rfind("0001,", 0), 0u) << row;
  EXPECT_NE(row.find(",done,"), std::string::npos) << row;

  // A second run into the same session appends shot 0002.
  const auto again = run_stickbend("live --replay " + shot.string() + " --out " + session.string() +
                                       " --headless --replay-lead 0.1 --no-motion-trigger",
                                   "timeout 30 ");
  EXPECT_NE(again.exit_code, 0) << "no motion trigger and no key: the replay ends without a shot";
  EXPECT_NE(again.output.find("ended without a trigger"), std::string::npos) << again.output;
  EXPECT_FALSE(fs::exists(session / "0002"));
  // One with a trigger appends shot 0002, and session.csv keeps 0001's row.
  const auto third = run_stickbend("live --replay " + shot.string() + " --out " + session.string() +
                                       " --headless --replay-lead 0.1",
                                   "timeout 90 ");
  ASSERT_EQ(third.exit_code, 0) << third.output;
  std::ifstream rows(session / "session.csv");
  std::string line, all;
  while (std::getline(rows, line)) all += line + "\n";
  EXPECT_NE(all.find("\n0001,"), std::string::npos) << all;
  EXPECT_NE(all.find("\n0002,"), std::string::npos) << all;
}

// Killed (SIGKILL) while processing: the shot is complete on disk and `process --resume`
// finishes the result from where it stopped.
TEST(LiveReplay, KilledWhileProcessingLeavesTheShotCompleteAndProcessResumesIt) {
  const fs::path shot = make_shot("kill", 10, 16);
  const fs::path session = scratch() / "session_kill";
  testing::RunningStickbend live("live --replay " + shot.string() + " --out " + session.string() +
                                 " --headless --replay-lead 0.1");
  ASSERT_TRUE(live.started());
  bool saved = false;
  int frames = 0;
  for (std::string line; (!saved || frames < 2) && live.next_line(line);) {
    if (line.empty() || line[0] != '{') continue;
    const json e = json::parse(line);
    saved = saved || e.at("event") == "saved";
    frames += e.at("event") == "frame";
  }
  live.send(SIGKILL);
  live.wait();
  ASSERT_TRUE(saved && frames >= 2) << live.output();

  const Shot live_shot = open_shot(session / "0001" / "shot");
  const fs::path result = session / "0001" / "result";
  ASSERT_FALSE(read_json(result / "report.json").at("complete").get<bool>()) << "killed before the end";
  // The shot names its template; the run's frame range comes from the report.
  const auto resumed = run_stickbend("process " + (session / "0001" / "shot").string() + " --out " + result.string() +
                                         " --resume",
                                     "timeout 90 ");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  const json report = read_json(result / "report.json");
  EXPECT_TRUE(report.at("complete").get<bool>());
  const int first = report.at("frame_range")[0].get<int>();
  EXPECT_EQ(report.at("frames").size(), live_shot.frames.size() - static_cast<std::size_t>(first));
  EXPECT_EQ(report.at("failed_frames").get<int>(), 0);
}

// Headless on a terminal, Enter triggers a shot (the coach's key when there is no window): live
// on a pseudo-terminal, motion trigger off, Enter typed once it is armed. The key lands in the
// replay's still lead, so the shot holds still frames only, which processing cannot track.
TEST(LiveReplay, EnterOnTheTerminalTriggersAShot) {
  const fs::path shot = make_shot("rising", 10, 16);
  const fs::path session = scratch() / "session_key";
  const std::string command = "exec timeout 60 " + std::string(STICKBEND_EXE) + " live --replay " + shot.string() +
                              " --out " + session.string() +
                              " --headless --no-motion-trigger --replay-lead 0.3 --posttrigger 0.03 2>&1";
  int terminal = -1;
  const pid_t pid = ::forkpty(&terminal, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0) << "forkpty";
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string output, line;
  json triggered, saved;
  bool typed = false;
  for (char c = 0;;) {
    pollfd p{terminal, POLLIN, 0};
    if (::poll(&p, 1, 60000) <= 0 || ::read(terminal, &c, 1) != 1) break;  // closed: live ended
    output += c;
    if (c != '\n') {
      line += c;
      continue;
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '{') {
      const json e = json::parse(line);
      if (e.at("event") == "armed" && !typed) typed = ::write(terminal, "\n", 1) == 1;
      if (e.at("event") == "triggered") triggered = e;
      if (e.at("event") == "saved") saved = e;
    }
    line.clear();
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(terminal);
  ASSERT_TRUE(typed) << output;
  ASSERT_FALSE(triggered.is_null()) << output;
  EXPECT_EQ(triggered.at("trigger"), "key") << output;
  ASSERT_FALSE(saved.is_null()) << output;
  const Shot kept = open_shot(session / "0001" / "shot");
  EXPECT_GE(kept.frames.size(), 2u) << "the trigger's frame and those after it";
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 3) << "still frames only: nothing to reconstruct\n" << output;
}

// Each is refused with a message that says what is wrong, before anything is armed.
TEST(LiveErrors, BadInputIsRefusedBeforeArming) {
  const fs::path shot = make_shot("rising", 10, 16);
  const auto refused = [](const std::string& args, const std::string& expected) {
    const auto run = run_stickbend("live " + args + " --headless", "timeout 30 ");
    EXPECT_NE(run.exit_code, 0) << args << "\n" << run.output;
    EXPECT_NE(run.output.find(expected), std::string::npos) << args << "\n" << run.output;
    EXPECT_EQ(run.output.find("\"armed\""), std::string::npos) << args << "\n" << run.output;
  };
  const fs::path cal = scratch() / "cal_640x480.yml";
  write_stereo_calibration(cal, placeholder_calibration(640, 480));
  refused("--replay " + shot.string() + " --calibration " + cal.string() + " --out " + (scratch() / "s1").string(),
          "is for 640x480 images but the cameras deliver 672x608");
  const fs::path empty_template = scratch() / "no_template";
  fs::create_directories(empty_template);
  refused("--replay " + shot.string() + " --template " + empty_template.string() + " --out " + (scratch() / "s2").string(),
          empty_template.string());
  refused("--camera nosuch-0 --camera nosuch-1 --calibration " + cal.string() + " --procedural --out " +
              (scratch() / "s3").string(),
          "nosuch-0");
  refused("--camera nosuch-0 --camera nosuch-1 --procedural --out " + (scratch() / "s4").string(), "--calibration");
  fs::create_directories(scratch() / "s5");
  std::ofstream(scratch() / "s5" / "notes.txt") << "mine";
  refused("--replay " + shot.string() + " --out " + (scratch() / "s5").string(), "no part of a live session");
  refused("--replay " + shot.string() + " --out " + (shot / "session").string(), "inside it");
  EXPECT_FALSE(fs::exists(scratch() / "s1") || fs::exists(scratch() / "s2") || fs::exists(scratch() / "s3") ||
               fs::exists(shot / "session"));
}

}  // namespace
}  // namespace sb
