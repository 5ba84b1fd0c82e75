#include "app/summary_command.h"

#include <algorithm>
#include <cstdio>
#include <memory>

#include "geometry/files.h"

namespace sb::app {

namespace fs = std::filesystem;

namespace {

std::string peak_cell(const std::optional<ShotPeak>& p, const char* format) {
  if (!p) return "-";
  char cell[48];
  std::snprintf(cell, sizeof cell, format, p->value, p->frame);
  return cell;
}

void print_table(const std::vector<ShotSummary>& shots) {
  std::printf("%-24s %-10s %6s %6s %8s %16s %16s %12s %9s  %s\n", "shot", "status", "frames", "failed", "doubtful",
              "max A-B (frame)", "max A-C (frame)", "tip mm", "ms/frame", "backend");
  for (const ShotSummary& s : shots) {
    const std::string name = s.shot.size() > 24 ? s.shot.substr(0, 21) + "..." : s.shot;
    const std::string doubtful = s.doubtful_frames ? std::to_string(*s.doubtful_frames) : "-";
    char ms[24] = "-";
    if (s.mean_ms_per_frame) std::snprintf(ms, sizeof ms, "%.0f", *s.mean_ms_per_frame);
    std::printf("%-24s %-10s %6d %6d %8s %16s %16s %12s %9s  %s\n", name.c_str(), to_string(s.status), s.frames,
                s.failed_frames, doubtful.c_str(), peak_cell(s.max_ab_deg, "%.2f (%d)").c_str(),
                peak_cell(s.max_ac_deg, "%.2f (%d)").c_str(), peak_cell(s.tip_deflection_mm, "%.1f (%d)").c_str(), ms,
                s.backend.empty() ? "-" : s.backend.c_str());
  }
  for (const ShotSummary& s : shots)
    if (!s.problem.empty()) std::printf("  %s (%s): %s\n", s.shot.c_str(), s.result.string().c_str(), s.problem.c_str());
  for (const ShotSummary& s : shots)
    if (!s.peak_may_be_in_failed_frames.empty())
      std::printf("  %s: maxima of the frames reconstructed; the bend may have peaked in %zu failed frames (from frame %d)\n",
                  s.shot.c_str(), s.peak_may_be_in_failed_frames.size(), s.peak_may_be_in_failed_frames.front());
}

}  // namespace

void report_summary(const std::vector<ShotSummary>& shots, const fs::path& out, const std::string& group_by) {
  print_table(shots);
  if (!out.empty()) {
    make_directories(out);
    write_summary_csv(out / "summary.csv", shots);
    write_summary_json(out / "summary.json", shots);
    write_summary_plot(out / "summary.png", shots, group_by);
    std::printf("wrote %s (summary.csv, summary.json, summary.png)\n", out.string().c_str());
  }
}

void add_summary_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> results;
    std::string out, group_by = "preset";
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("summary", "One table over the result directories of many shots");
  cmd->footer(
      "Columns: shot, its labels (player, stick, preset: shot.json's \"labels\"), status, frames, failed and\n"
      "doubtful frames, the maxima of A-B and A-C with their frames and times, the peak tip deflection, mean\n"
      "wall ms a frame and the backend. A result that is incomplete or failed is listed as such; a shot whose\n"
      "bend may have peaked in frames that failed (at an end of the shot, or beside frames near its maximum)\n"
      "is named under the table, and peak_may_be_in_failed_frames counts those frames (CSV; JSON: lists them).\n"
      "Exit status: 0 when every result is complete; 3 when any is incomplete or failed (listed with why);\n"
      "1 on an error in the options; 100 and up for a command line CLI11 rejects.");
  cmd->add_option("RESULT", args->results, "result directories ('stickbend process --out')")->required();
  cmd->add_option("--out", args->out, "write summary.csv, summary.json and summary.png into this directory");
  cmd->add_option("--group-by", args->group_by, "the label whose values group the maxima in summary.png")
      ->capture_default_str();
  cmd->callback([args] {
    std::vector<ShotSummary> shots;
    for (const std::string& r : args->results) shots.push_back(summarize_result(r));
    report_summary(shots, args->out, args->group_by);
    const auto unfinished = std::count_if(shots.begin(), shots.end(),
                                          [](const ShotSummary& s) { return s.status != ResultStatus::complete; });
    if (unfinished > 0) {
      std::fprintf(stderr, "stickbend: %ld of %zu results are incomplete or failed (listed above)\n",
                   static_cast<long>(unfinished), shots.size());
      throw CLI::RuntimeError(3);
    }
  });
}

}  // namespace sb::app
