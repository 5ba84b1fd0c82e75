#include "capture/shot.h"

#include "geometry/files.h"
#include "geometry/json_errors.h"
#include "geometry/json_number.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <tuple>

namespace sb {

namespace fs = std::filesystem;

namespace {

const char* pixel_format_name(PixelFormat f) { return f == PixelFormat::mono8 ? "mono8" : "rgb8"; }

int expected_cv_type(PixelFormat f) { return f == PixelFormat::mono8 ? CV_8UC1 : CV_8UC3; }

bool has_png_signature(const fs::path& path) {
  static constexpr char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  char head[8] = {};
  std::ifstream in(path, std::ios::binary);
  return in.read(head, sizeof(head)) && std::equal(head, head + 8, kSignature);
}

ShotInfo parse_shot_json(const fs::path& path) {
  std::ifstream in = open_for_reading(path, "missing: not a shot directory (no shot.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, json_problem(e));
  }
  if (!j.is_object()) throw FileError(path, "not a shot description (a JSON object with format \"stickbend-shot\")");
  try {
    if (j.value("format", "") != "stickbend-shot") {
      throw FileError(path, "'format' is not \"stickbend-shot\"");
    }
    const auto whole = [&](const char* key, std::int64_t min, std::int64_t max) {
      try {
        return static_cast<int>(whole_number(j.at(key), min, max, std::string("'") + key + "'"));
      } catch (const std::invalid_argument& e) {
        throw FileError(path, e.what());
      }
    };
    const int version = whole("version", 0, std::numeric_limits<int>::max());
    if (version != kShotFormatVersion) {
      throw FileError(path, "shot format version " + std::to_string(version) +
                                " is unknown; this stickbend reads version " +
                                std::to_string(kShotFormatVersion));
    }
    // A field of the given type, or an error that names it.
    const auto field = [&]<typename T>(const char* key, const char* what) {
      try {
        return j.at(key).get<T>();
      } catch (const nlohmann::json::exception&) {
        throw FileError(path, std::string("'") + key + "' is missing or not " + what);
      }
    };
    ShotInfo info;
    info.fps = field.template operator()<double>("fps", "a number (frames per second)");
    // Up to 65535 a side: the image readers' limit.
    info.width = whole("width", 1, 65535);
    info.height = whole("height", 1, 65535);
    const std::string pf = field.template operator()<std::string>("pixel_format", "a string (mono8 or rgb8)");
    if (pf == "mono8") info.pixel_format = PixelFormat::mono8;
    else if (pf == "rgb8") info.pixel_format = PixelFormat::rgb8;
    else throw FileError(path, "pixel_format '" + pf + "' is not mono8 or rgb8");
    info.frame_count = whole("frame_count", 0, std::numeric_limits<int>::max());
    info.cameras = field.template operator()<std::vector<std::string>>("cameras", "a list of two folder names");
    info.calibration = field.template operator()<std::string>("calibration", "a file name (calibration.yml)");
    if (info.fps <= 0 || info.width <= 0 || info.height <= 0 || info.frame_count < 0) {
      throw FileError(path, "fps, width and height must be positive and frame_count not negative");
    }
    if (info.cameras.size() != 2) throw FileError(path, "'cameras' must name exactly two cameras");
    if (const auto labels = j.find("labels"); labels != j.end()) {
      const bool strings = labels->is_object() && std::all_of(labels->begin(), labels->end(),
                                                              [](const nlohmann::json& v) { return v.is_string(); });
      if (!strings) throw FileError(path, "'labels' must be an object of strings, e.g. {\"player\": \"P7\"}");
      info.labels = labels->get<std::map<std::string, std::string>>();
    }
    for (const char* key : {"format", "version", "fps", "width", "height", "pixel_format",
                            "frame_count", "cameras", "calibration", "labels"}) {
      j.erase(key);
    }
    info.extra = j;
    return info;
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, "missing or mistyped field: " + json_problem(e));
  }
}

std::vector<FrameRecord> parse_frames_csv(const fs::path& path, int frame_count) {
  std::ifstream in = open_for_reading(path, "missing (every shot has frames.csv)");
  std::string line;
  std::getline(in, line);
  if (line.rfind("index,t0_ns,t1_ns,dropped", 0) != 0) {
    throw FileError(path, "header is not 'index,t0_ns,t1_ns,dropped'");
  }
  std::vector<FrameRecord> frames;
  std::int64_t last_t0 = std::numeric_limits<std::int64_t>::min(), last_t1 = last_t0;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    if (line.back() == '\r') line.pop_back();
    FrameRecord r;
    int dropped = 0;
    char c1 = 0, c2 = 0, c3 = 0;
    std::istringstream row(line);
    std::string rest;
    if (!(row >> r.index >> c1 >> r.t0_ns >> c2 >> r.t1_ns >> c3 >> dropped) || c1 != ',' ||
        c2 != ',' || c3 != ',' || (dropped != 0 && dropped != 1) || (row >> rest)) {
      throw FileError(path, "line " + std::to_string(line_no) + " is malformed: '" + line + "'");
    }
    if (r.index != static_cast<int>(frames.size())) {
      throw FileError(path, "line " + std::to_string(line_no) + " has index " +
                                std::to_string(r.index) + ", expected " + std::to_string(frames.size()));
    }
    r.dropped = dropped == 1;
    // Each camera's clock runs forward (equal is allowed: a source without timestamps writes 0);
    // a dropped frame's may be anything.
    if (!r.dropped) {
      for (const auto& [t, last, camera] : {std::tuple{r.t0_ns, last_t0, 0}, std::tuple{r.t1_ns, last_t1, 1}}) {
        if (t < last)
          throw FileError(path, "line " + std::to_string(line_no) + ": camera " + std::to_string(camera) +
                                    "'s timestamp " + std::to_string(t) + " ns is before the previous frame's " +
                                    std::to_string(last) + " ns (timestamps go backwards)");
      }
      last_t0 = r.t0_ns;
      last_t1 = r.t1_ns;
    }
    frames.push_back(r);
  }
  if (static_cast<int>(frames.size()) != frame_count) {
    throw FileError(path, "has " + std::to_string(frames.size()) + " rows but shot.json says " +
                              std::to_string(frame_count) + " frames");
  }
  return frames;
}

}  // namespace

std::string frame_file_name(int index, const char* extension) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d", index);
  return name + std::string(extension);
}

std::string Shot::missing_images(int index) const {
  std::string lost;
  for (int camera = 0; camera < 2; ++camera)
    if (const fs::path path = image_path(camera, index); !fs::exists(path))
      lost += (lost.empty() ? "image missing: " : " and ") + (fs::path(info.cameras[static_cast<std::size_t>(camera)]) / path.filename()).string();
  return lost;
}

fs::path Shot::image_path(int camera, int index) const {
  return dir / info.cameras.at(static_cast<std::size_t>(camera)) / frame_file_name(index);
}

Shot open_shot(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw FileError(dir, "not a directory (expected a shot directory)");
  Shot shot;
  shot.dir = dir;
  shot.info = parse_shot_json(dir / "shot.json");
  shot.calibration = read_stereo_calibration(dir / shot.info.calibration);
  if (shot.calibration.image_width != shot.info.width ||
      shot.calibration.image_height != shot.info.height) {
    throw FileError(dir / shot.info.calibration,
                    "calibration is for " + std::to_string(shot.calibration.image_width) + "x" +
                        std::to_string(shot.calibration.image_height) + " images but the shot's are " +
                        std::to_string(shot.info.width) + "x" + std::to_string(shot.info.height));
  }
  shot.frames = parse_frames_csv(dir / "frames.csv", shot.info.frame_count);
  // A camera's whole folder gone is a broken copy, not frames to skip one by one.
  for (const std::string& camera : shot.info.cameras)
    if (!fs::is_directory(dir / camera))
      throw FileError(dir / camera, "missing: shot.json names the cameras' folders " + shot.info.cameras[0] + " and " +
                                        shot.info.cameras[1] + ", and this one is not there (an incomplete copy?)");
  for (FrameRecord& r : shot.frames) {
    if (r.dropped) continue;
    if (const std::string lost = shot.missing_images(r.index); !lost.empty()) {
      r.missing = true;
      shot.warnings.push_back("frame " + std::to_string(r.index) + ": " + lost + "; the frame will be skipped");
    }
  }
  return shot;
}

namespace {

// shot.json as ShotWriter writes it, and frames.csv: the one form of both, which a shot's
// identity is taken of too.
nlohmann::json shot_json(const ShotInfo& info) {
  nlohmann::json j = info.extra;
  j["format"] = "stickbend-shot";
  j["version"] = kShotFormatVersion;
  j["fps"] = info.fps;
  j["width"] = info.width;
  j["height"] = info.height;
  j["pixel_format"] = pixel_format_name(info.pixel_format);
  if (!info.labels.empty()) j["labels"] = info.labels;
  j["frame_count"] = info.frame_count;
  j["cameras"] = info.cameras;
  j["calibration"] = info.calibration;
  return j;
}

void write_frames_csv(std::ostream& out, const std::vector<FrameRecord>& frames) {
  out << "index,t0_ns,t1_ns,dropped\n";
  for (const FrameRecord& r : frames) out << r.index << ',' << r.t0_ns << ',' << r.t1_ns << ',' << (r.dropped ? 1 : 0) << '\n';
}

}  // namespace

std::string shot_identity(const Shot& shot) {
  nlohmann::json info = shot_json(shot.info);
  info.erase("labels");
  std::ostringstream text;
  text << info.dump() << '\n';
  write_frames_csv(text, shot.frames);
  std::uint64_t hash = 14695981039346656037ull;  // FNV-1a
  for (const unsigned char c : text.str()) hash = (hash ^ c) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

std::optional<fs::path> named_template(const Shot& shot) {
  const auto named = shot.info.extra.find("template");
  if (named == shot.info.extra.end() || !named->is_string()) return std::nullopt;
  return shot.dir / named->get<std::string>();
}

StereoPair read_stereo_pair(const Shot& shot, int index) {
  if (index < 0 || index >= static_cast<int>(shot.frames.size())) {
    throw FrameError(index, "no such frame (the shot has " + std::to_string(shot.frames.size()) + ")");
  }
  const FrameRecord& r = shot.frames[static_cast<std::size_t>(index)];
  if (r.dropped) throw FrameError(index, "dropped during capture");
  StereoPair pair;
  for (int cam = 0; cam < 2; ++cam) {
    const fs::path path = shot.image_path(cam, index);
    if (!fs::exists(path)) throw FrameError(index, path.string() + ": image missing");
    // Opening a FIFO would wait for a writer for ever.
    if (!fs::is_regular_file(path))
      throw FrameError(index, path.string() + ": not a regular file (a FIFO, a device or a folder named as a frame)");
    // imread goes by the bytes, not the name: a JPEG named .png would be read, lossy.
    if (!has_png_signature(path)) throw FrameError(index, path.string() + ": not a PNG file (corrupt, or another format named .png: shots hold lossless PNG)");
    // Read unchanged (IMREAD_COLOR would convert silently) so a mono/colour mix-up is reported.
    cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    if (raw.empty()) throw FrameError(index, path.string() + ": not a readable image (corrupt?)");
    if (raw.cols != shot.info.width || raw.rows != shot.info.height) {
      throw FrameError(index, path.string() + ": image is " + std::to_string(raw.cols) + "x" +
                                  std::to_string(raw.rows) + ", shot.json says " +
                                  std::to_string(shot.info.width) + "x" + std::to_string(shot.info.height));
    }
    if (raw.type() != expected_cv_type(shot.info.pixel_format)) {
      throw FrameError(index, path.string() + ": image channels do not match pixel_format " +
                                  pixel_format_name(shot.info.pixel_format));
    }
    (cam == 0 ? pair.left : pair.right) = raw;
  }
  return pair;
}

const ProductKind& shot_product() {
  static const ProductKind kind{"shot", "shot.json", {"shot.json", "frames.csv", "calibration.yml", "cam0", "cam1", "truth"},
                                [](const fs::path& dir) {
                                  std::ifstream in(dir / "shot.json");
                                  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
                                  return j.is_object() && j.value("format", "") == "stickbend-shot";
                                }};
  return kind;
}

ShotWriter::ShotWriter(fs::path dir, ShotInfo info, StereoCalibration calibration, bool force)
    : dir_(std::move(dir)), info_(std::move(info)), calibration_(std::move(calibration)), force_(force) {
  if (calibration_.image_width != info_.width || calibration_.image_height != info_.height) {
    throw std::invalid_argument("ShotWriter: calibration image size differs from the shot's");
  }
  check_product_directory(dir_, shot_product(), force_);
  staging_ = dir_;
  staging_ += ".partial";
  std::error_code ec;
  fs::remove_all(staging_, ec);
  for (const std::string& cam : info_.cameras) fs::create_directories(staging_ / cam);
}

ShotWriter::~ShotWriter() = default;

void ShotWriter::write_frame(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped) {
  if (finished_) throw std::logic_error("ShotWriter: write_frame after finish");
  FrameRecord r;
  r.index = static_cast<int>(frames_.size());
  r.t0_ns = t0_ns;
  r.t1_ns = t1_ns;
  r.dropped = dropped;
  const cv::Mat* images[2] = {&pair.left, &pair.right};
  for (int cam = 0; cam < 2; ++cam) {
    const cv::Mat& image = *images[cam];
    if (image.empty()) {
      if (!dropped) throw std::invalid_argument("ShotWriter: empty image in a frame not marked dropped");
      continue;
    }
    if (image.cols != info_.width || image.rows != info_.height ||
        image.type() != expected_cv_type(info_.pixel_format)) {
      throw std::invalid_argument("ShotWriter: image size or type differs from the shot's");
    }
    const fs::path path = staging_ / info_.cameras[static_cast<std::size_t>(cam)] / frame_file_name(r.index);
    // Fast PNG compression (set_png_compression): capture and synth write hundreds of frames a
    // second. Encoded here and written with a checked stream: cv::imwrite reports success on a
    // full disk.
    std::vector<std::uint8_t> png;
    if (!cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, png_compression_})) {
      throw FileError(path, "cannot encode image");
    }
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    out.close();
    if (!out) throw FileError(path, "cannot write image (disk full?)");
  }
  frames_.push_back(r);
}

void ShotWriter::finish() {
  if (finished_) return;
  info_.frame_count = static_cast<int>(frames_.size());
  write_file_atomically(staging_ / "frames.csv", [&](std::ostream& out) { write_frames_csv(out, frames_); }, false);
  write_stereo_calibration(staging_ / info_.calibration, calibration_);
  write_file_atomically(staging_ / "shot.json", [&](std::ostream& out) { out << shot_json(info_).dump(2) << '\n'; },
                        false);
  install_product_directory(staging_, dir_, shot_product(), force_);
  finished_ = true;
}

}  // namespace sb
