// Import of shots recorded elsewhere: two videos or two image sequences into the shot format.
#pragma once

#include "capture/shot.h"

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sb {

struct ImportOptions {
  // Each side is a video file (anything OpenCV's VideoCapture opens) or an image pattern
  // (contains * ? or [, e.g. "dir/left_*.png", sorted by name).
  std::string left;
  std::map<std::string, std::string> labels;  // shot.json's labels (player, stick, ...)
  std::string right;
  std::filesystem::path calibration;
  double fps = 0;  // 0: the left video's own rate; image sequences then need it (else 275)
  // Empty: mono8 when the first left image is grey (one channel, or three equal ones), else rgb8.
  std::optional<PixelFormat> pixel_format;
  bool force = false;  // write into an OUT that holds no shot, replacing only a shot's entries
  std::function<void(int done)> progress;
};

struct ImportReport {
  std::filesystem::path shot_dir;
  int frames = 0;
  int width = 0, height = 0;
  double fps = 0;
  PixelFormat pixel_format = PixelFormat::mono8;
  // Frames of the longer input beyond the shorter one's end, left out (0 when they match).
  int trimmed_left = 0;
  int trimmed_right = 0;
  std::vector<std::string> warnings;
};

// Writes the shot at `out`. Throws sb::FileError for an unreadable input, inputs of different
// image sizes, or a calibration for another size; different lengths are trimmed and reported.
ImportReport import_shot(const ImportOptions& options, const std::filesystem::path& out);

}  // namespace sb
