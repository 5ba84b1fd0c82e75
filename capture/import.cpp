#include "capture/import.h"

#include "capture/chessboard_calibration.h"
#include "geometry/files.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cctype>
#include <memory>
#include <optional>
#include <string>

namespace sb {

namespace fs = std::filesystem;

namespace {

// One side of the import: frames in order from a video or an image list.
class FrameInput {
 public:
  explicit FrameInput(const std::string& spec) : spec_(spec) {
    if (spec.find_first_of("*?[") != std::string::npos) {
      try {
        files_ = glob_files(spec);
      } catch (const CalibrationError&) {
        throw FileError(spec, "no image matches this pattern");
      }
      return;
    }
    if (!fs::exists(spec)) throw FileError(spec, "no such video (or give an image pattern with *)");
    video_ = std::make_unique<cv::VideoCapture>(spec);
    if (!video_->isOpened()) throw FileError(spec, "not a video OpenCV can open");
  }

  double video_fps() const { return video_ ? video_->get(cv::CAP_PROP_FPS) : 0; }

  // The next frame, or an empty Mat at the end.
  cv::Mat next() {
    cv::Mat frame;
    if (video_) {
      video_->read(frame);
    } else if (next_file_ < files_.size()) {
      const fs::path& path = files_[next_file_++];
      frame = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
      if (frame.empty()) throw FileError(path, "not a readable image");
      if (frame.depth() != CV_8U) throw FileError(path, "not an 8-bit image");
    }
    return frame;
  }

  // Frames after the current one, counted without decoding images.
  int count_rest() {
    if (!video_) return static_cast<int>(files_.size() - next_file_);
    int n = 0;
    while (video_->grab()) ++n;
    return n;
  }

  const std::string& spec() const { return spec_; }
  const std::vector<fs::path>& files() const { return files_; }

 private:
  std::string spec_;
  std::vector<fs::path> files_;
  std::size_t next_file_ = 0;
  std::unique_ptr<cv::VideoCapture> video_;
};

bool is_grey(const cv::Mat& m) {
  if (m.channels() == 1) return true;
  if (m.channels() != 3) return false;
  cv::Mat ch[3];
  cv::split(m, ch);
  return cv::countNonZero(ch[0] != ch[1]) == 0 && cv::countNonZero(ch[1] != ch[2]) == 0;
}

cv::Mat convert(const cv::Mat& m, PixelFormat f) {
  cv::Mat out;
  const int ch = m.channels();
  if (f == PixelFormat::mono8) {
    if (ch == 1) return m;
    cv::cvtColor(m, out, ch == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  } else {
    if (ch == 3) return m;
    cv::cvtColor(m, out, ch == 4 ? cv::COLOR_BGRA2BGR : cv::COLOR_GRAY2BGR);
  }
  return out;
}

std::string size_text(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

// The frame number a file name ends in ("left_000012.png": 12); none without digits there.
std::optional<long long> frame_number(const fs::path& file) {
  const std::string stem = file.stem().string();
  std::size_t digits = stem.size();
  while (digits > 0 && std::isdigit(static_cast<unsigned char>(stem[digits - 1]))) --digits;
  if (digits == stem.size() || stem.size() - digits > 18) return std::nullopt;
  return std::stoll(stem.substr(digits));
}

// Two image lists pair by position: where both number their files, the n-th of each must be
// as far on from its list's first frame (the cameras may number from different starts), or one
// side lost an image and every pair after it is out of step.
void check_lists_pair(const FrameInput& left, const FrameInput& right) {
  const std::size_t n = std::min(left.files().size(), right.files().size());
  std::optional<long long> left_first, right_first;
  for (std::size_t i = 0; i < n; ++i) {
    const fs::path &a = left.files()[i], &b = right.files()[i];
    const std::optional<long long> x = frame_number(a), y = frame_number(b);
    if (!x || !y) return;  // not numbered: nothing to check by
    if (i == 0) left_first = x, right_first = y;
    const long long x_on = *x - *left_first, y_on = *y - *right_first;
    if (x_on != y_on)
      throw FileError(x_on < y_on ? a : b,
                      "the image lists do not pair frame by frame: the left's image " + std::to_string(i + 1) + " (" +
                          a.filename().string() + ") is " + std::to_string(x_on) + " frames on from its first, the right's (" +
                          b.filename().string() + ") " + std::to_string(y_on) + "; this one has no partner (a lost "
                          "image? remove its partner or import the range before it)");
  }
}

}  // namespace

ImportReport import_shot(const ImportOptions& o, const fs::path& out) {
  const StereoCalibration calibration = read_stereo_calibration(o.calibration);
  FrameInput inputs[2] = {FrameInput(o.left), FrameInput(o.right)};
  check_lists_pair(inputs[0], inputs[1]);
  cv::Mat first[2] = {inputs[0].next(), inputs[1].next()};
  for (int i = 0; i < 2; ++i) {
    if (first[i].empty()) throw FileError(inputs[i].spec(), "has no frames");
  }
  if (first[0].size() != first[1].size()) {
    throw FileError(o.right, "frames are " + size_text(first[1]) + " but the left's (" + o.left + ") are " +
                                 size_text(first[0]));
  }
  if (first[0].cols != calibration.image_width || first[0].rows != calibration.image_height) {
    throw FileError(o.calibration, "calibration is for " + std::to_string(calibration.image_width) + "x" +
                                       std::to_string(calibration.image_height) + " images but the inputs are " +
                                       size_text(first[0]));
  }

  ImportReport report;
  report.shot_dir = out;
  report.width = first[0].cols;
  report.height = first[0].rows;
  report.pixel_format = o.pixel_format.value_or(is_grey(first[0]) ? PixelFormat::mono8 : PixelFormat::rgb8);
  report.fps = o.fps > 0 ? o.fps : inputs[0].video_fps();
  if (!(report.fps > 0)) {
    report.fps = 275.0;
    report.warnings.push_back("the frame rate is unknown (no --fps, no rate in the input): assumed 275 fps");
  }

  ShotInfo info;
  info.fps = report.fps;
  info.width = report.width;
  info.height = report.height;
  info.pixel_format = report.pixel_format;
  info.extra["import"] = {{"left", o.left}, {"right", o.right}};
  info.labels = o.labels;
  ShotWriter writer(out, info, calibration, o.force);
  StereoPair pair{first[0], first[1]};
  while (!pair.left.empty() && !pair.right.empty()) {
    if (pair.left.size() != first[0].size() || pair.right.size() != first[0].size()) {
      throw FileError(pair.left.size() != first[0].size() ? o.left : o.right,
                      "frame " + std::to_string(report.frames) + " is " +
                          size_text(pair.left.size() != first[0].size() ? pair.left : pair.right) +
                          ", the first frame is " + size_text(first[0]));
    }
    const auto t = static_cast<std::int64_t>(report.frames * 1e9 / report.fps);
    writer.write_frame({convert(pair.left, report.pixel_format), convert(pair.right, report.pixel_format)}, t, t);
    ++report.frames;
    if (o.progress) o.progress(report.frames);
    pair = {inputs[0].next(), inputs[1].next()};
  }
  // One side ended: what remains of the other is left out, and said so.
  if (!pair.left.empty()) report.trimmed_left = 1 + inputs[0].count_rest();
  if (!pair.right.empty()) report.trimmed_right = 1 + inputs[1].count_rest();
  for (int side = 0; side < 2; ++side) {
    const int trimmed = side == 0 ? report.trimmed_left : report.trimmed_right;
    if (trimmed > 0) {
      report.warnings.push_back("the " + std::string(side == 0 ? "left" : "right") + " input has " +
                                std::to_string(trimmed) + " more frames than the other; trimmed to " +
                                std::to_string(report.frames));
    }
  }
  writer.finish();
  return report;
}

}  // namespace sb
