// A capture written as a shot: the acquisition core feeding a ShotWriter, plus capture.json
// (what was lost and why) next to frames.csv, whose `dropped` column marks the same rows.
#pragma once

#include "capture/acquisition.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sb {

struct ShotCaptureOptions {
  AcquisitionOptions acquisition;
  // The rig's calibration; without one the shot gets a nominal placeholder (and says so), as
  // when capturing the chessboard images the calibration is made from.
  std::optional<std::filesystem::path> calibration;
  nlohmann::json settings = nlohmann::json::object();  // camera ids, trigger, ... for shot.json
  std::map<std::string, std::string> labels;            // shot.json's labels (player, stick, ...)
  // true: during the capture the writer appends raw frames to OUT.partial/spool/ (a plain
  // sequential write, which keeps up with 2 x 275 fps where PNG encoding does not); they
  // become the shot's PNGs once the capture ends. false: PNGs are written while capturing.
  bool spool = true;
  bool force = false;  // write into an OUT that holds no shot, replacing only a shot's entries
  std::function<void(int done, int total)> convert_progress;
};

struct ShotCaptureResult {
  AcquisitionReport acquisition;
  bool shot_written = false;  // false: only OUT.partial is left (see error)
  std::string error;          // the acquisition's error, or why the shot could not be finished
  std::vector<std::string> warnings;
  double convert_seconds = 0;  // spool to PNG, after the capture
};

// The report as JSON, as capture.json stores it.
nlohmann::json to_json(const AcquisitionReport& report);

ShotCaptureResult capture_shot(FrameSource& source, const ShotCaptureOptions& options,
                               const std::filesystem::path& out);

}  // namespace sb
