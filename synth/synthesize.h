// `stickbend synth`: a synthetic shot in the shot format, with exact ground truth.
#pragma once

#include "synth/rig.h"
#include "synth/stick_motion.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sb::synth {

struct SynthOptions {
  std::string preset = "slapshot";
  std::optional<BendModel> bend_model;  // unset: the preset's (three-point)
  int frames = 40;
  // The frame where the bend peaks; unset: at the preset's peak_at of the shot. One past the last
  // frame gives a shot of the rise alone: the first frames of a longer shot, image for image
  // (tests use it for short shots that start straight).
  std::optional<int> peak_frame;
  std::uint64_t seed = 1;
  double noise_sigma = 2.0;  // grey levels
  int samples_per_pixel = 3;
  // Shutter time for motion blur (s); 0: an instantaneous shutter. With blur, the samples of a
  // pixel are spread over the exposure, one scene instant each.
  double exposure_s = 0;
  RigParams rig;
  // shot.json's labels; "preset" is the preset's name unless given.
  std::map<std::string, std::string> labels;
  // The template bundle to bend; empty: the procedural stick, built on the fly.
  std::optional<std::filesystem::path> template_dir;
  int threads = 0;  // 0: all cores
  bool force = false;  // write into an OUT that holds no shot, replacing only a shot's entries
  // Called after each frame with (frames done, frames in all).
  std::function<void(int, int)> progress;
};

struct SynthReport {
  std::filesystem::path shot_dir;
  int frames = 0;
  int template_vertices = 0;
  std::vector<int> stick_pixels[2];  // per camera, per frame
  double max_angle_ab_deg = 0;       // from the truth meshes' marker frames
  double max_angle_ac_deg = 0;
  int max_angle_ac_frame = 0;
  double render_seconds = 0;
  double total_seconds = 0;
};

// The frame of a `frames`-frame shot where the bend peaks.
int peak_frame(const ShotPreset& preset, int frames);
// The frame where the bend of the shot these options make peaks.
int peak_frame(const SynthOptions& options);
// Whether a shot whose bend peaks at `peak` starts before the bend does (the first-frame
// alignment needs a straight stick): the bend rises over rise_s to its peak.
bool starts_straight(const ShotPreset& preset, int peak, double fps);
// The fewest frames for a shot that starts straight with its peak at peak_at of the shot.
int frames_to_start_straight(const ShotPreset& preset, double fps);

// Empty where the shot these options make starts straight; else why `process` cannot start it
// (the first frame's alignment needs a straight stick), and which --frames or --peak-frame would.
std::string bent_start_problem(const SynthOptions& options);

// Writes the shot into `out` (atomically: `out.partial` until it is complete). Throws
// std::invalid_argument for bad options and FileError for files it cannot write.
SynthReport synthesize_shot(const SynthOptions& options, const std::filesystem::path& out);

}  // namespace sb::synth
