#include "capture/capture_shot.h"

#include "geometry/files.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <optional>

namespace sb {

namespace fs = std::filesystem;

namespace {

// Room kept free on the shot's disk for frames.csv, shot.json, the calibration and
// capture.json: a disk that fills up mid-capture still gets a valid shot of what was written.
class DiskReserve {
 public:
  DiskReserve(fs::path path, std::uintmax_t bytes) : path_(std::move(path)) {
    std::ofstream out(path_, std::ios::binary);
    const std::vector<char> zeros(64 * 1024, 0);
    for (std::uintmax_t done = 0; out && done < bytes; done += zeros.size()) {
      out.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
    }
    out.flush();
    if (!out) throw FileError(path_, "cannot reserve " + std::to_string(bytes / 1024) + " KiB: the disk is full");
  }
  ~DiskReserve() { release(); }
  void release() {
    std::error_code ec;
    fs::remove(path_, ec);
  }

 private:
  fs::path path_;
};

// Raw frames, one file each, written while capturing and replayed into the ShotWriter after:
// each raw file is deleted once its PNG exists, so a disk that filled up with raw frames still
// has room for the (smaller) PNGs. Rows remember which images exist (a dropped pair may have
// one or none).
class Spool {
 public:
  Spool(fs::path dir, const ShotInfo& info) : dir_(std::move(dir)) {
    make_directories(dir_);
    type_ = info.pixel_format == PixelFormat::mono8 ? CV_8UC1 : CV_8UC3;
    size_ = cv::Size(info.width, info.height);
    bytes_ =
        static_cast<std::size_t>(info.width) * static_cast<std::size_t>(info.height) * (type_ == CV_8UC1 ? 1u : 3u);
  }

  std::size_t frame_bytes() const { return bytes_; }

  void write(const StereoPair& pair, std::int64_t t0, std::int64_t t1, bool dropped) {
    const Row row{t0, t1, dropped, {!pair.left.empty(), !pair.right.empty()}};
    const cv::Mat* images[2] = {&pair.left, &pair.right};
    for (int c = 0; c < 2; ++c) {
      if (!row.has[c]) continue;
      const fs::path p = path(c, size());
      std::ofstream out(p, std::ios::binary);
      out.write(reinterpret_cast<const char*>(images[c]->data), static_cast<std::streamsize>(bytes_));
      out.close();
      if (!out) throw FileError(p, "cannot write the raw frame (disk full?)");
    }
    rows_.push_back(row);
  }

  int size() const { return static_cast<int>(rows_.size()); }

  // Writes every spooled pair into `writer`, deleting each raw frame after.
  void replay(ShotWriter& writer, const std::function<void(int, int)>& progress) {
    for (int i = 0; i < size(); ++i) {
      const Row& row = rows_[static_cast<std::size_t>(i)];
      cv::Mat images[2];
      for (int c = 0; c < 2; ++c) {
        if (!row.has[c]) continue;
        images[c].create(size_, type_);
        std::ifstream in(path(c, i), std::ios::binary);
        in.read(reinterpret_cast<char*>(images[c].data), static_cast<std::streamsize>(bytes_));
        if (!in) throw FileError(path(c, i), "cannot read the raw frame back");
      }
      writer.write_frame({images[0], images[1]}, row.t0, row.t1, row.dropped);
      for (int c = 0; c < 2; ++c) {
        std::error_code ec;
        fs::remove(path(c, i), ec);
      }
      if (progress) progress(i + 1, size());
    }
  }

  void remove() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

 private:
  struct Row {
    std::int64_t t0, t1;
    bool dropped;
    bool has[2];
  };
  fs::path path(int c, int i) const { return dir_ / ("cam" + std::to_string(c) + "_" + frame_file_name(i, ".raw")); }

  fs::path dir_;
  int type_ = CV_8UC1;
  cv::Size size_;
  std::size_t bytes_ = 0;
  std::vector<Row> rows_;
};

std::uintmax_t reserve_bytes(const AcquisitionOptions& a, double fps) {
  double pairs = a.frames > 0 ? a.frames : a.seconds * fps;
  if (a.pretrigger_s > 0) pairs = std::max(pairs, a.pretrigger_s * fps);
  // ~30 bytes a frames.csv row, ~80 a capture.json row at worst; 64 KiB for the rest.
  return 64 * 1024 + static_cast<std::uintmax_t>(std::min(pairs, 1e6) * 128);
}

}  // namespace

nlohmann::json to_json(const AcquisitionReport& r) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const CameraCounts& c : r.cameras) {
    cameras.push_back(
        {{"received", c.received}, {"incomplete", c.incomplete}, {"lost", c.lost}, {"unplaced", c.unplaced}, {"ring_full", c.overflow}});
  }
  nlohmann::json dropped = nlohmann::json::array();
  for (const DroppedPair& d : r.dropped) dropped.push_back({{"index", d.index}, {"reason", d.reason}});
  return {{"pairs", r.pairs},
          {"pairs_complete", r.pairs_complete},
          {"pairs_dropped", r.pairs_dropped},
          {"unpaired", r.unpaired},
          {"cameras", cameras},
          {"dropped", dropped},
          {"ring_pairs", r.ring_pairs},
          {"ring_high_water", r.ring_high_water},
          {"seconds", r.seconds},
          {"acquired_pairs_per_s", r.acquired_pairs_per_s},
          {"written_pairs_per_s", r.written_pairs_per_s},
          {"stopped_because", r.stopped_because},
          {"error", r.error}};
}

ShotCaptureResult capture_shot(FrameSource& source, const ShotCaptureOptions& options, const fs::path& out) {
  ShotCaptureResult result;
  ShotInfo info;
  info.fps = source.fps();
  info.width = source.width();
  info.height = source.height();
  info.pixel_format = source.pixel_format();
  info.extra["capture"] = options.settings;
  info.labels = options.labels;
  StereoCalibration calibration;
  if (options.calibration) {
    calibration = read_stereo_calibration(*options.calibration);
    if (calibration.image_width != info.width || calibration.image_height != info.height) {
      throw FileError(*options.calibration, "calibration is for " + std::to_string(calibration.image_width) + "x" +
                                                std::to_string(calibration.image_height) +
                                                " images but the cameras deliver " + std::to_string(info.width) + "x" +
                                                std::to_string(info.height));
    }
  } else {
    calibration = placeholder_calibration(info.width, info.height);
    info.extra["calibration_placeholder"] = true;
    result.warnings.push_back(
        "no --calibration: calibration.yml is a placeholder; replace it with the output of "
        "stickbend calibrate before processing this shot");
  }
  ShotWriter writer(out, info, calibration, options.force);
  std::optional<Spool> spool;
  if (options.spool) spool.emplace(writer.staging_dir() / "spool", info);
  // Spooling, the reserve also holds the first pair's PNGs (at most raw size).
  DiskReserve reserve(writer.staging_dir() / "reserve.tmp",
                      reserve_bytes(options.acquisition, info.fps) + (spool ? 2 * spool->frame_bytes() : 0));
  result.acquisition = acquire_pairs(source, options.acquisition,
                                     [&](const StereoPair& pair, std::int64_t t0, std::int64_t t1, bool dropped) {
                                       if (spool) {
                                         spool->write(pair, t0, t1, dropped);
                                       } else {
                                         writer.write_frame(pair, t0, t1, dropped);
                                       }
                                     });
  result.error = result.acquisition.error;
  if (result.acquisition.pairs == 0) {
    if (result.error.empty()) result.error = "no frame pair was captured";
    return result;
  }
  const auto add_error = [&](const std::string& e) {
    result.error = result.error.empty() ? e : result.error + "; " + e;
  };
  reserve.release();
  if (spool) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      spool->replay(writer, options.convert_progress);
    } catch (const std::exception& e) {
      add_error("converting the capture to PNG after " + std::to_string(writer.frames_written()) + " of " +
                std::to_string(spool->size()) + " pairs: " + e.what());
    }
    spool->remove();
    result.convert_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  try {
    write_file_atomically(
        writer.staging_dir() / "capture.json",
        [&](std::ostream& o) { o << to_json(result.acquisition).dump(2) << '\n'; }, false);
    writer.finish();
    result.shot_written = true;
  } catch (const std::exception& e) {
    add_error("the shot could not be finished (" + std::string(e.what()) + "); the " +
              std::to_string(writer.frames_written()) + " pairs written are in " + writer.staging_dir().string());
  }
  return result;
}

}  // namespace sb
