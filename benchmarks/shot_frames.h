// The inputs `bench` and `compare` time and compare on: a shot's frames held in memory and the
// template to fit, or a small synthetic shot made on the fly.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "capture/shot.h"
#include "stick_template/stick_template.h"

namespace sb::bench {

// A shot's camera-0 images in mono and camera-1 images, frames [0, count), read once so that
// timing sees no disk. Throws FileError / FrameError for a shot that cannot be read.
struct LoadedFrames {
  Shot shot;
  std::vector<cv::Mat> left, right;
};
LoadedFrames load_frames(const std::filesystem::path& shot_dir, int count);

// The template to fit: the shot's own (truth/template, as `synth` writes it) where it has one,
// else the built-in procedural stick.
StickTemplate shot_template(const std::filesystem::path& shot_dir);

// A small synthetic slap shot (1 sample per pixel) in a new temporary directory; `what` names
// the command in progress output.
std::filesystem::path synthesize_temporary_shot(int frames, const std::string& what);

}  // namespace sb::bench
