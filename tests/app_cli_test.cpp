// Runs the stickbend program itself: help texts, a small synth + eval round, and bad input.
#include "capture/shot.h"

#include <gtest/gtest.h>

#include "cli_test_support.h"

#include <array>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

using sb::testing::CommandRun;
CommandRun run(const std::string& args) { return sb::testing::run_stickbend(args); }

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

TEST(AppCli, HelpListsEverySubcommand) {
  const CommandRun help = run("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* sub : {"template", "check-template", "synth", "process", "eval", "demo", "devices", "calibrate",
                          "import", "cameras", "capture", "capture-bench", "render", "view", "bench", "compare", "summary",
                          "batch"}) {
    EXPECT_NE(help.output.find(sub), std::string::npos) << sub << " missing from:\n" << help.output;
    const CommandRun sub_help = run(std::string(sub) + " --help");
    EXPECT_EQ(sub_help.exit_code, 0) << sub;
    EXPECT_NE(sub_help.output.find("Usage"), std::string::npos) << sub;
  }
  const CommandRun none = run("");
  EXPECT_NE(none.exit_code, 0) << "a subcommand is required";
}

TEST(AppCli, DemoTooShortToStartStraightIsAClearErrorBeforeAnyWork) {
  const fs::path dir = temp_dir("cli_demo_short");
  const CommandRun demo = run("demo --frames 20 --out " + (dir / "demo").string());
  EXPECT_NE(demo.exit_code, 0);
  EXPECT_NE(demo.output.find("starts already bent"), std::string::npos) << demo.output;
  EXPECT_NE(demo.output.find("--frames 36 or more, or --peak-frame 16"), std::string::npos) << demo.output;
  EXPECT_FALSE(fs::exists(dir / "demo" / "shot")) << "nothing synthesized";
  const CommandRun early_peak = run("demo --frames 8 --peak-frame 12 --out " + (dir / "demo").string());
  EXPECT_NE(early_peak.exit_code, 0);
  EXPECT_NE(early_peak.output.find("use --peak-frame 16 or more"), std::string::npos) << early_peak.output;
  EXPECT_FALSE(fs::exists(dir / "demo" / "shot")) << "nothing synthesized";
}

TEST(AppCli, SynthThenEvalTruthAgainstItself) {
  const fs::path dir = temp_dir("cli_synth");
  write_text(dir / "rig.json", R"({"width": 160, "height": 144, "focal_px": 240})");
  const CommandRun synth = run("synth --preset wristshot --frames 3 --samples 1 --rig " + (dir / "rig.json").string() +
                        " --out " + (dir / "shot").string());
  ASSERT_EQ(synth.exit_code, 0) << synth.output;
  EXPECT_NE(synth.output.find("stick pixels per frame"), std::string::npos) << synth.output;
  EXPECT_NE(synth.output.find("maximum bend: A-B"), std::string::npos) << synth.output;
  // Three frames of a shot peaking at 45% start bent: made, with the word that process cannot start them.
  EXPECT_NE(synth.output.find("synth: warning: a 3-frame wristshot starts already bent"), std::string::npos)
      << synth.output;
  const sb::Shot shot = sb::open_shot(dir / "shot");
  EXPECT_EQ(shot.info.frame_count, 3);

  fs::create_directories(dir / "out");
  fs::copy(dir / "shot" / "truth" / "meshes", dir / "out" / "meshes");
  const CommandRun eval = run("eval " + (dir / "out").string() + " --truth " + (dir / "shot").string() + " --json " +
                       (dir / "eval.json").string());
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("failed: 0"), std::string::npos) << eval.output;

  // process: a template path that does not exist, no template at all, a bad frame range.
  const std::string shot_dir = (dir / "shot").string();
  const CommandRun missing = run("process " + shot_dir + " --template " + (dir / "no_template").string() + " --out " +
                                 (dir / "p1").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("no_template"), std::string::npos) << missing.output;
  // Without --template the shot's own is used; a shot that names none is refused.
  fs::copy(dir / "shot", dir / "shot_no_template", fs::copy_options::recursive);
  std::ifstream info_in(dir / "shot" / "shot.json");
  nlohmann::json info = nlohmann::json::parse(info_in);
  info.erase("template");
  std::ofstream(dir / "shot_no_template" / "shot.json") << info.dump();
  const CommandRun none = run("process " + (dir / "shot_no_template").string() + " --out " + (dir / "p2").string());
  EXPECT_NE(none.exit_code, 0) << none.output;
  EXPECT_NE(none.output.find("--template DIR or --procedural (shot.json names none)"), std::string::npos) << none.output;
  const CommandRun range = run("process " + shot_dir + " --template " + shot_dir + "/truth/template --frames 2:9 --out " +
                               (dir / "p3").string());
  EXPECT_NE(range.exit_code, 0);
  EXPECT_NE(range.output.find("not within the shot's 3 frames"), std::string::npos) << range.output;
  const CommandRun empty = run("process " + shot_dir + " --template " + shot_dir + "/truth/template --frames 2:2 --out " +
                               (dir / "p4").string());
  EXPECT_NE(empty.exit_code, 0);
  EXPECT_NE(empty.output.find("frame range 2:2 is empty"), std::string::npos) << empty.output;
  for (const char* out : {"p1", "p2", "p3", "p4"}) EXPECT_FALSE(fs::exists(dir / out / "report.json")) << out;
  EXPECT_NE(eval.output.find("shaft 0.00 mm"), std::string::npos) << eval.output;
  EXPECT_TRUE(fs::exists(dir / "eval.json"));
}

TEST(AppCli, BadInputGivesClearErrorsAndNoOutput) {
  const fs::path dir = temp_dir("cli_bad");
  const CommandRun preset = run("synth --preset curling --out " + (dir / "a").string());
  EXPECT_NE(preset.exit_code, 0);
  EXPECT_NE(preset.output.find("curling"), std::string::npos) << preset.output;

  write_text(dir / "rig.json", R"({"baseline": 0.7})");
  const CommandRun rig = run("synth --frames 1 --rig " + (dir / "rig.json").string() + " --out " + (dir / "b").string());
  EXPECT_NE(rig.exit_code, 0);
  EXPECT_NE(rig.output.find("unknown key 'baseline'"), std::string::npos) << rig.output;
  EXPECT_FALSE(fs::exists(dir / "b"));
  write_text(dir / "huge.json", R"({"width": 100000, "height": 100000})");
  const CommandRun huge = run("synth --frames 1 --rig " + (dir / "huge.json").string() + " --out " + (dir / "b").string());
  EXPECT_NE(huge.exit_code, 0);
  EXPECT_NE(huge.output.find("images of 16 to 8192 px a side"), std::string::npos) << huge.output;
  EXPECT_FALSE(fs::exists(dir / "b"));

  const CommandRun eval = run("eval " + dir.string() + " --truth " + dir.string());
  EXPECT_NE(eval.exit_code, 0);
  EXPECT_NE(eval.output.find("shot.json"), std::string::npos) << eval.output;
}

// Issue 14.1: synth and import refuse an --out that holds something other than a shot, and with
// --force replace only a shot's own files there; a shot they wrote is replaced without asking.
TEST(AppCli, OutputThatIsNoShotIsRefusedAndForceKeepsOtherFiles) {
  const fs::path dir = temp_dir("cli_out_guard");
  const fs::path v = dir / "v";
  fs::create_directories(v);
  write_text(v / "keep", "x");
  const std::string synth = "synth --frames 1 --samples 1 --rig " + (dir / "rig.json").string() + " --out ";
  write_text(dir / "rig.json", R"({"width": 96, "height": 80, "focal_px": 150})");
  const CommandRun refused = run(synth + v.string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("--force"), std::string::npos) << refused.output;
  EXPECT_TRUE(fs::exists(v / "keep")) << "the user's file is gone";
  EXPECT_FALSE(fs::exists(v / "shot.json"));
  EXPECT_FALSE(fs::exists(dir / "v.partial")) << "refused before any work";

  const CommandRun forced = run(synth + v.string() + " --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_TRUE(fs::exists(v / "keep"));
  EXPECT_NO_THROW(sb::open_shot(v));

  const fs::path shot = dir / "shot";
  ASSERT_EQ(run(synth + shot.string()).exit_code, 0);
  const CommandRun again = run(synth + shot.string());  // a shot: replaced
  EXPECT_EQ(again.exit_code, 0) << again.output;

  // import over the same directory with the user's file: refused, then forced.
  const fs::path frames = dir / "frames";
  fs::create_directories(frames);
  for (int cam = 0; cam < 2; ++cam)
    fs::copy_file(shot / ("cam" + std::to_string(cam)) / "000000.png", frames / ("c" + std::to_string(cam) + "_0.png"));
  const std::string import = "import --left '" + (frames / "c0_*.png").string() + "' --right '" +
                             (frames / "c1_*.png").string() + "' --calibration " + (shot / "calibration.yml").string() +
                             " --out " + v.string();
  fs::remove(v / "shot.json");  // no longer a shot
  const CommandRun import_refused = run(import);
  EXPECT_NE(import_refused.exit_code, 0) << import_refused.output;
  EXPECT_TRUE(fs::exists(v / "keep"));
  const CommandRun import_forced = run(import + " --force");
  EXPECT_EQ(import_forced.exit_code, 0) << import_forced.output;
  EXPECT_TRUE(fs::exists(v / "keep"));
  EXPECT_FALSE(fs::exists(v / "truth")) << "the synthetic truth of the old files is not left beside an imported shot";

  const CommandRun empty = run(std::string("synth --frames 1 --samples 1 --out ''"));
  EXPECT_NE(empty.exit_code, 0) << empty.output;
}

// Issue 14.7: a run in which every frame failed is not a success.
TEST(AppCli, ProcessWhereEveryFrameFailsExitsNonZero) {
  const fs::path dir = temp_dir("cli_all_failed");
  write_text(dir / "rig.json", R"({"width": 96, "height": 80, "focal_px": 150})");
  const fs::path shot = dir / "shot";
  ASSERT_EQ(run("synth --frames 2 --samples 1 --rig " + (dir / "rig.json").string() + " --out " + shot.string()).exit_code, 0);
  const CommandRun r = run("process " + shot.string() + " --template " + (shot / "truth" / "template").string() +
                           " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("every one of the 2 frames failed"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "out" / "report.json")) << "the reasons are kept";
  // Issue 14.12: eval has nothing to measure, and says so instead of "mean RMS 0.00 mm".
  const CommandRun eval = run("eval " + (dir / "out").string() + " --truth " + shot.string());
  EXPECT_EQ(eval.exit_code, 3) << eval.output;
  EXPECT_NE(eval.output.find("no frame"), std::string::npos) << eval.output;
  EXPECT_EQ(eval.output.find("mean RMS"), std::string::npos) << eval.output;
  const CommandRun help = run("process --help");
  EXPECT_NE(help.output.find("Exit status"), std::string::npos) << help.output;

  // Markers on collinear vertices are the --markers file's fault, named before any work; an
  // --out under a file names that file.
  write_text(dir / "markers.json", R"({"markers": [{"name": "A", "vertices": [0, 0, 1]},
    {"name": "B", "vertices": [5, 6, 7]}, {"name": "C", "vertices": [8, 9, 10]}]})");
  const std::string process = "process " + shot.string() + " --template " + (shot / "truth" / "template").string();
  const CommandRun markers = run(process + " --markers " + (dir / "markers.json").string() + " --out " +
                                 (dir / "with_markers").string());
  EXPECT_EQ(markers.exit_code, 1) << markers.output;
  EXPECT_NE(markers.output.find("markers.json: does not fit the template: labels: marker frame A has collinear vertices"),
            std::string::npos)
      << markers.output;
  EXPECT_FALSE(fs::exists(dir / "with_markers" / "report.json"));
  write_text(dir / "a_file", "x");
  const CommandRun under_file = run(process + " --out " + (dir / "a_file" / "out").string());
  EXPECT_EQ(under_file.exit_code, 1) << under_file.output;
  EXPECT_NE(under_file.output.find((dir / "a_file").string() + " is a file, not a directory"), std::string::npos)
      << under_file.output;
}

// Issue 14.10: numbers on the command line mean what they say, or are errors.
// Ctrl-C stops process after the frame in hand, says what is left and how to go on, and the
// run resumes to the end (killed, it left a resumable result without a word).
TEST(AppCli, CtrlCStopsProcessAndSaysHowToGoOn) {
  const fs::path dir = temp_dir("cli_sigint");
  const std::string shot = (dir / "shot").string(), out = (dir / "out").string();
  ASSERT_EQ(run("synth --frames 6 --peak-frame 16 --samples 1 --out " + shot).exit_code, 0);
  const std::string process = "process " + shot + " --template " + shot + "/truth/template --out " + out;
  sb::testing::RunningStickbend running(process);
  ASSERT_TRUE(running.started());
  std::string line;
  while (running.next_line(line) && line.rfind("process: 1/6", 0) != 0) {
  }
  running.send(SIGINT);
  while (running.next_line(line)) {
  }
  EXPECT_EQ(running.wait(), 130) << running.output();
  EXPECT_NE(running.output().find("stickbend: interrupted: cancelled after"), std::string::npos) << running.output();
  EXPECT_NE(running.output().find("--resume continues it"), std::string::npos) << running.output();
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir / "out" / "report.json"));
  EXPECT_FALSE(report.at("complete").get<bool>());
  EXPECT_LT(report.at("frames").size(), 6u);
  const CommandRun resumed = run(process + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_TRUE(nlohmann::json::parse(std::ifstream(dir / "out" / "report.json")).at("complete").get<bool>());
}

TEST(AppCli, ProcessRefusesLenientNumbers) {
  const fs::path dir = temp_dir("cli_lenient");
  const std::string base = "process " + dir.string() + " --procedural --out " + (dir / "out").string();
  for (const char* frames : {"1e1:3", "0:1abc", "-1:3", "0x2:3", "12345678901:"}) {
    const CommandRun r = run(base + " --frames " + frames);
    EXPECT_NE(r.exit_code, 0) << frames << ": " << r.output;
    EXPECT_NE(r.output.find("--frames"), std::string::npos) << frames << ": " << r.output;
  }
  for (const char* weight : {"nan", "inf", "-1", "0", "1e4x"}) {
    const CommandRun r = run(base + " --line-weight " + weight);
    EXPECT_NE(r.exit_code, 0) << weight << ": " << r.output;
    EXPECT_NE(r.output.find("finite positive"), std::string::npos) << weight << ": " << r.output;
  }
  // A weight the bend step's system cannot hold in double (it failed as "singular" after the
  // output was made), and a seed CLI11 would wrap round to 2^64 - 1.
  const CommandRun heavy = run(base + " --line-weight 1e300");
  EXPECT_NE(heavy.exit_code, 0);
  EXPECT_NE(heavy.output.find("not in range"), std::string::npos) << heavy.output;
  const CommandRun seed = run(base + " --curve-seed -1");
  EXPECT_NE(seed.exit_code, 0);
  EXPECT_NE(seed.output.find("must be a whole number"), std::string::npos) << seed.output;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing written";
  // Issue 14.9: a 300-digit number is named by its length, not quoted whole.
  const CommandRun huge = run("synth --frames " + std::string(300, '9') + " --out " + (dir / "huge").string());
  EXPECT_NE(huge.exit_code, 0);
  EXPECT_NE(huge.output.find("300-digit number"), std::string::npos) << huge.output;
  EXPECT_LT(huge.output.size(), 200u) << huge.output;
}
