// `stickbend summary`: one row per result directory (docs/output-format.md), read from its
// report.json, and the table written as CSV, JSON and a PNG of all shots at once.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/bend_plot.h"

namespace sb {

// The largest value of an angle or deflection over a shot's reconstructed frames.
struct ShotPeak {
  double value = 0;
  int frame = -1;
  double time_s = 0;
};

enum class ResultStatus {
  complete,    // report.json says complete and at least one frame was reconstructed
  incomplete,  // report.json is not final (the run was interrupted, or still runs), or meshes it lists are gone
  failed,      // every frame failed, or there is no readable report.json (see `problem`)
};
const char* to_string(ResultStatus status);

struct ShotSummary {
  std::filesystem::path result;  // the result directory
  std::string shot;              // the shot directory's name (the result's when no report names it)
  ResultStatus status = ResultStatus::failed;
  std::string problem;           // why the status is not `complete`
  std::map<std::string, std::string> labels;  // the shot's labels (player, stick, preset, ...)
  std::string backend;
  int frames = 0;                // frames processed so far
  int failed_frames = 0;
  std::optional<int> doubtful_frames;  // absent where the report grades no frame
  std::optional<ShotPeak> max_ab_deg, max_ac_deg, tip_deflection_mm;
  // Failed frames where the bend may have peaked above the maxima (BendPeakWatch's rule).
  std::vector<int> peak_may_be_in_failed_frames;
  std::optional<double> mean_ms_per_frame;  // wall time of every processed frame, failed ones too
  std::vector<BendSample> track;            // the reconstructed frames, for the plot
};

// Never throws for a damaged or missing result: that is a row with status `failed` or
// `incomplete` and the reason in `problem`.
ShotSummary summarize_result(const std::filesystem::path& result_dir);

// Each written atomically. CSV: one header row, then one row per shot (empty cells where a
// value is absent). JSON: {"format": "stickbend-summary", "version": 1, "shots": [...]}, null
// where a value is absent.
void write_summary_csv(const std::filesystem::path& path, const std::vector<ShotSummary>& shots);
void write_summary_json(const std::filesystem::path& path, const std::vector<ShotSummary>& shots);
// Left: each shot's A-C angle over time on one axis. Right: each shot's maximum A-C (filled)
// and A-B (open) in a column per value of the label `group_by` ("(none)" where a shot lacks it).
void write_summary_plot(const std::filesystem::path& path, const std::vector<ShotSummary>& shots,
                        const std::string& group_by);

}  // namespace sb
