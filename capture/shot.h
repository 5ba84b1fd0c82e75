// The shot directory: the contract between capture, import, synth (writers) and process
// (reader). docs/shot-format.md is its specification; kShotFormatVersion its version.
#pragma once

#include "capture/stereo_calibration.h"
#include "geometry/files.h"

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb {

inline constexpr int kShotFormatVersion = 1;

enum class PixelFormat { mono8, rgb8 };

// "000042.png": six digits from 0, for camera images and per-frame files alike.
std::string frame_file_name(int index, const char* extension = ".png");

struct ShotInfo {
  double fps = 275.0;
  int width = 672;
  int height = 608;
  PixelFormat pixel_format = PixelFormat::mono8;
  int frame_count = 0;
  std::vector<std::string> cameras = {"cam0", "cam1"};
  std::string calibration = "calibration.yml";
  // What the shot is of, for tables over many shots: "player", "stick", "preset", ... (optional).
  std::map<std::string, std::string> labels;
  // Optional fields (template path, capture settings, notes), kept as written.
  nlohmann::json extra = nlohmann::json::object();
};

// One row of frames.csv. `dropped`: the capture lost this pair (or one image of it); its
// images may be absent. `missing`: set by open_shot when an image that should exist does not.
struct FrameRecord {
  int index = 0;
  std::int64_t t0_ns = 0;
  std::int64_t t1_ns = 0;
  bool dropped = false;
  bool missing = false;

  bool usable() const { return !dropped && !missing; }
};

struct Shot {
  std::filesystem::path dir;
  ShotInfo info;
  StereoCalibration calibration;
  std::vector<FrameRecord> frames;
  // Problems that leave the shot usable (missing frames, ...), one line each.
  std::vector<std::string> warnings;

  std::filesystem::path image_path(int camera, int index) const;
  // "image missing: cam1/000003.png" (both named where both are), or empty where both exist.
  std::string missing_images(int index) const;
};

struct StereoPair {
  cv::Mat left;   // camera 0: CV_8UC1 (mono8) or CV_8UC3 BGR (rgb8)
  cv::Mat right;  // camera 1
};

// A frame that cannot be used (missing, corrupt, wrong size); process reports and skips it.
class FrameError : public std::runtime_error {
 public:
  FrameError(int index, const std::string& problem)
      : std::runtime_error("frame " + std::to_string(index) + ": " + problem), index_(index) {}
  int index() const { return index_; }

 private:
  int index_;
};

// Reads and checks a shot: shot.json (format, version, sizes), the calibration (its image size
// must match), frames.csv (one row per frame, indices 0..N-1) and that every frame's images
// exist. Errors that make the shot unusable throw sb::FileError; missing frames are marked and
// listed in Shot::warnings.
Shot open_shot(const std::filesystem::path& dir);

// A fingerprint of what makes the shot this shot (16 hex digits), from what is in memory (a
// live shot is still being written while it is processed): shot.json as it is written, without
// its labels (which may be edited after a shot is processed), and frames.csv. process records
// it in report.json; eval refuses a result made from another shot.
std::string shot_identity(const Shot& shot);

// The template bundle shot.json names ("template", relative to the shot or absolute), if any.
std::optional<std::filesystem::path> named_template(const Shot& shot);

// Reads one frame pair; throws FrameError for a dropped, missing, corrupt or wrongly sized image.
StereoPair read_stereo_pair(const Shot& shot, int index);

// The shot directory as a kind of output directory (geometry/files.h): one whose shot.json
// says "stickbend-shot" is replaced by a new shot; another non-empty one only with force.
const ProductKind& shot_product();

// Writes a shot into "<dir>.partial" and moves it onto `dir` in finish(): a shot directory
// that exists under its own name is always complete. Without finish() (an exception, a crash),
// only the .partial directory is left. An existing `dir` that holds no shot is refused at
// construction unless `force`, and then only the shot's own entries in it are replaced.
class ShotWriter {
 public:
  ShotWriter(std::filesystem::path dir, ShotInfo info, StereoCalibration calibration, bool force = false);
  ~ShotWriter();
  ShotWriter(const ShotWriter&) = delete;
  ShotWriter& operator=(const ShotWriter&) = delete;

  // zlib level of the PNGs (default 1). live writes 0: twice as fast to encode, 1.7x the bytes,
  // so the shot is on disk sooner and takes less CPU from the processing beside it.
  void set_png_compression(int level) { png_compression_ = level; }
  // Writes the pair for the next frame index; an empty image is allowed only when dropped.
  void write_frame(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped = false);
  // The directory being written, for extra content such as truth/.
  const std::filesystem::path& staging_dir() const { return staging_; }
  int frames_written() const { return static_cast<int>(frames_.size()); }
  // Writes frames.csv, calibration and shot.json, then renames the directory into place.
  void finish();

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  ShotInfo info_;
  StereoCalibration calibration_;
  std::vector<FrameRecord> frames_;
  bool force_ = false;
  bool finished_ = false;
  int png_compression_ = 1;
};

}  // namespace sb
