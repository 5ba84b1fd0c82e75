// Many shots: `stickbend batch` through GNU parallel, `stickbend summary` against the per-shot
// reports, and the Slurm array task run by hand.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.h"
#include "synth/synthesize.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using sb::testing::CommandRun;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A 4-frame shot of the rise alone (it starts straight, as a tracked shot does), small enough
// that three of them go through batch in seconds.
fs::path make_shot(const fs::path& dir, int seed, const std::string& player) {
  sb::synth::SynthOptions o;
  o.frames = 4;
  o.peak_frame = 16;
  o.seed = static_cast<std::uint64_t>(seed);
  o.samples_per_pixel = 1;
  o.labels = {{"player", player}};
  sb::synth::synthesize_shot(o, dir);
  return dir;
}

json read_json(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The summary's row for a result agrees with what that result's report.json says.
void expect_row_matches_report(const json& row, const fs::path& result) {
  SCOPED_TRACE(result.string());
  const json report = read_json(result / "report.json");
  int failed = 0;
  for (const json& f : report.at("frames")) failed += !f.at("ok").get<bool>();
  EXPECT_EQ(row.at("status"), "complete");
  EXPECT_EQ(row.at("frames").get<int>(), static_cast<int>(report.at("frames").size()));
  EXPECT_EQ(row.at("failed_frames").get<int>(), failed);
  EXPECT_EQ(row.at("failed_frames").get<int>(), report.at("failed_frames").get<int>());
  EXPECT_EQ(row.at("max_ab_deg").at("value").get<double>(), report.at("max_angle_ab_deg").get<double>());
  EXPECT_EQ(row.at("max_ab_deg").at("frame").get<int>(), report.at("max_angle_ab_frame").get<int>());
  EXPECT_EQ(row.at("max_ac_deg").at("value").get<double>(), report.at("max_angle_ac_deg").get<double>());
  EXPECT_EQ(row.at("max_ac_deg").at("frame").get<int>(), report.at("max_angle_ac_frame").get<int>());
  EXPECT_EQ(row.at("labels"), report.at("labels"));
  EXPECT_EQ(row.at("backend"), report.at("backend"));
  EXPECT_EQ(row.at("shot"), fs::path(report.at("shot").get<std::string>()).filename().string());
}

TEST(Batch, ThreeShotsAFailedOneAndASummaryOfTheirReports) {
  const fs::path dir = scratch("batch");
  const fs::path a = make_shot(dir / "slap_a", 7, "P1"), b = make_shot(dir / "slap_b", 8, "P2"),
                 c = make_shot(dir / "slap_c", 9, "P3");
  // Shot c: one camera image cut short, so that frame alone fails.
  const std::string image = read_text(c / "cam1" / "000002.png");
  std::ofstream(c / "cam1" / "000002.png", std::ios::binary) << image.substr(0, 200);
  // And a directory that is no shot: its job fails, the others go on.
  fs::create_directories(dir / "not_a_shot");
  const fs::path out = dir / "out";
  const std::string shots = a.string() + " " + b.string() + " " + c.string() + " " + (dir / "not_a_shot").string();

  // Without GNU parallel: a clear error before anything is written.
  const CommandRun no_parallel = sb::testing::run_stickbend("batch " + shots + " --out " + out.string(), "env PATH=/nonexistent ");
  EXPECT_EQ(no_parallel.exit_code, 1) << no_parallel.output;
  EXPECT_NE(no_parallel.output.find("batch needs GNU parallel"), std::string::npos) << no_parallel.output;
  EXPECT_FALSE(fs::exists(out));

  const CommandRun run = sb::testing::run_stickbend("batch " + shots + " --out " + out.string() + " --jobs 2");
  EXPECT_EQ(run.exit_code, 3) << run.output;
  EXPECT_NE(run.output.find("1 of 4 shots failed"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("0004-not_a_shot: process ended with exit status 1"), std::string::npos) << run.output;

  const json summary = read_json(out / "summary.json");
  ASSERT_EQ(summary.at("shots").size(), 4u);
  const std::vector<std::string> names = {"0001-slap_a", "0002-slap_b", "0003-slap_c"};
  for (std::size_t i = 0; i < names.size(); ++i) expect_row_matches_report(summary["shots"][i], out / names[i]);
  EXPECT_EQ(summary["shots"][0]["labels"], json({{"player", "P1"}, {"preset", "slapshot"}}));
  EXPECT_EQ(summary["shots"][0]["failed_frames"], 0);
  EXPECT_EQ(summary["shots"][1]["failed_frames"], 0);
  EXPECT_EQ(summary["shots"][2]["failed_frames"], 1);  // the corrupt frame, counted
  const json& failed = summary["shots"][3];
  EXPECT_EQ(failed["status"], "failed");
  EXPECT_EQ(failed["shot"], "not_a_shot");
  EXPECT_NE(failed["problem"].get<std::string>().find("0004-not_a_shot.log"), std::string::npos) << failed;
  EXPECT_NE(read_text(out / "logs" / "0004-not_a_shot.log").find("shot.json"), std::string::npos);
  for (const std::string& name : names)
    EXPECT_NE(read_text(out / "logs" / (name + ".log")).find("processed 4 frames"), std::string::npos) << name;

  // The CSV holds the same rows; the PNG is a whole image.
  const std::string csv = read_text(out / "summary.csv");
  EXPECT_EQ(count(csv, "\n"), 5u) << csv;
  EXPECT_NE(csv.find("slap_c,P3,,slapshot,complete,4,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("not_a_shot,,,,failed,0,0,"), std::string::npos) << csv;
  const cv::Mat png = cv::imread((out / "summary.png").string());
  EXPECT_EQ(png.cols, 1400);
  EXPECT_EQ(png.rows, 560);

  // Again without --resume: refused, nothing touched.
  const CommandRun again = sb::testing::run_stickbend("batch " + shots + " --out " + out.string());
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_NE(again.output.find("pass --resume"), std::string::npos) << again.output;

  // Shot b cut off after two frames: --resume finishes it and skips the complete ones.
  json report_b = read_json(out / names[1] / "report.json");
  report_b["complete"] = false;
  report_b["frames"] = json(std::vector<json>(report_b["frames"].begin(), report_b["frames"].begin() + 2));
  std::ofstream(out / names[1] / "report.json") << report_b.dump();
  const std::string log_a = read_text(out / "logs" / (names[0] + ".log"));
  const CommandRun resumed =
      sb::testing::run_stickbend("batch " + shots + " --out " + out.string() + " --jobs 2 --resume");
  EXPECT_EQ(resumed.exit_code, 3) << resumed.output;  // not_a_shot still fails
  EXPECT_NE(resumed.output.find("2 to process, 2 complete already"), std::string::npos) << resumed.output;
  const std::string log_b = read_text(out / "logs" / (names[1] + ".log"));
  EXPECT_EQ(count(log_b, "batch: "), 2u) << log_b;  // both runs' logs kept
  EXPECT_NE(log_b.find("processed 4 frames (2 resumed)"), std::string::npos) << log_b;
  EXPECT_EQ(read_text(out / "logs" / (names[0] + ".log")), log_a);  // a complete shot is not run again
  expect_row_matches_report(read_json(out / "summary.json")["shots"][1], out / names[1]);
  EXPECT_TRUE(read_json(out / names[1] / "report.json")["complete"].get<bool>());
}

TEST(Batch, SlurmArrayTaskProcessesTheShotOfItsLine) {
  const fs::path script = fs::path(STICKBEND_SOURCE_DIR) / "scripts" / "slurm" / "process-array.sbatch";
  for (const char* file : {"process-array.sbatch", "submit.sh"}) {
    const std::string check = "bash -n " + (script.parent_path() / file).string();
    EXPECT_EQ(std::system(check.c_str()), 0) << check;
  }
  const fs::path dir = scratch("slurm");
  const fs::path first = make_shot(dir / "wrist_1", 11, "P4"), second = make_shot(dir / "wrist_2", 12, "P5");
  std::ofstream(dir / "shots.txt") << first.string() << '\n' << second.string() << '\n';
  const fs::path out = dir / "out";
  const std::string task = "bash " + script.string() + " " + (dir / "shots.txt").string() + " " + out.string();
  const std::string env = "SLURM_ARRAY_TASK_ID=2 STICKBEND=" + std::string(STICKBEND_EXE) + " ";
  const auto shell = [](const std::string& command) {
    CommandRun r;
    FILE* pipe = ::popen((command + " 2>&1 </dev/null").c_str(), "r");
    char buffer[4096];
    while (pipe && std::fgets(buffer, sizeof buffer, pipe)) r.output += buffer;
    const int status = pipe ? ::pclose(pipe) : -1;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
  };

  const CommandRun run = shell(env + task);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_FALSE(fs::exists(out / "0001-wrist_1"));
  const json report = read_json(out / "0002-wrist_2" / "report.json");
  EXPECT_TRUE(report["complete"].get<bool>());
  EXPECT_EQ(fs::weakly_canonical(report["shot"].get<std::string>()), fs::weakly_canonical(second));
  EXPECT_EQ(report["labels"]["player"], "P5");

  const CommandRun again = shell(env + task);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("complete already"), std::string::npos) << again.output;

  // The summary job lists both lines: the one that never ran as failed, not dropped.
  const CommandRun summary =
      shell("STICKBEND=" + std::string(STICKBEND_EXE) + " bash " + script.string() + " --summary " +
            (dir / "shots.txt").string() + " " + out.string());
  EXPECT_EQ(summary.exit_code, 3) << summary.output;
  const json rows = read_json(out / "summary.json")["shots"];
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["status"], "failed");
  expect_row_matches_report(rows[1], out / "0002-wrist_2");
}

}  // namespace
