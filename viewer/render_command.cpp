#include "viewer/render_command.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iostream>

#include "capture/shot.h"
#include "geometry/files.h"
#include "geometry/stats.h"
#include "viewer/offscreen.h"
#include "viewer/result.h"

namespace sb::viewer {
namespace fs = std::filesystem;
namespace {

void write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

// A result whose run did not finish is drawn as far as it went, with a word that it stops there.
void warn_if_unfinished(const ResultIndex& index, std::ostream& log) {
  std::ifstream in(index.dir / "report.json");
  if (!in) return;  // a shot's truth has none
  const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  if (report.is_object() && report.value("complete", true) == false)
    log << "warning: the run of " << index.dir.string() << " did not finish (report.json \"complete\": false): "
        << "it holds " << index.frames.size() << " frames' meshes; `stickbend process ... --resume` finishes it\n";
}

// A frame's image, NNNNNN.png, or one left half-written by an interrupted render (.partial-PID).
bool is_render_file(const std::string& name) {
  const std::string base = name.substr(0, name.find(".partial-"));
  if (base == "render.mp4") return true;
  return base.size() == 10 && base.ends_with(".png") &&
         std::all_of(base.begin(), base.begin() + 6, [](unsigned char c) { return std::isdigit(c) != 0; });
}

// The directory --all writes is the render's: frames an earlier render left there would read as
// part of this one (a shorter result's 2 frames among a longer one's 8), so they go first. A
// directory holding anything else is someone else's, and refused.
void clear_earlier_render(const fs::path& dir, std::ostream& log) {
  std::error_code error;
  if (!fs::exists(dir, error)) return;
  if (!fs::is_directory(dir, error)) throw ResultError("--out " + dir.string() + " is a file; --all writes a directory");
  std::vector<fs::path> earlier;
  std::vector<std::string> other;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && is_render_file(name))
      earlier.push_back(entry.path());
    else
      other.push_back(name);
  }
  if (!other.empty())
    throw ResultError("--out " + dir.string() + " holds files no render writes (" + other.front() +
                      (other.size() > 1 ? ", ..." : "") + "); give a new or empty directory");
  for (const fs::path& path : earlier) fs::remove(path);
  if (!earlier.empty())
    log << "replacing an earlier render in " << dir.string() << " (" << earlier.size() << " files)\n";
}

}  // namespace

std::pair<int, int> parse_size(const std::string& text) {
  const std::size_t x = text.find('x');
  try {
    if (x != std::string::npos) {
      std::size_t used_w = 0, used_h = 0;
      const int w = std::stoi(text.substr(0, x), &used_w);
      const int h = std::stoi(text.substr(x + 1), &used_h);
      if (used_w == x && used_h == text.size() - x - 1 && w > 0 && h > 0) return {w, h};
    }
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("--size '" + text + "': expected WIDTHxHEIGHT, e.g. 1280x720");
}

RenderReport run_render(const RenderJob& job, std::ostream& log) {
  const ResultIndex index = scan_result(job.result);
  warn_if_unfinished(index, log);
  std::vector<std::size_t> positions;
  if (job.frame) {
    const auto it = std::find(index.frames.begin(), index.frames.end(), *job.frame);
    if (it == index.frames.end()) {
      throw ResultError(index.dir.string() + ": frame " + std::to_string(*job.frame) + " has no mesh (frames with meshes: " +
                        std::to_string(index.frames.front()) + " .. " + std::to_string(index.frames.back()) + ", " +
                        std::to_string(index.frames.size()) + " in all).");
    }
    positions.push_back(static_cast<std::size_t>(it - index.frames.begin()));
  } else {
    for (std::size_t i = 0; i < index.frames.size(); ++i) positions.push_back(i);
  }
  if (job.frame) {
    std::string extension = job.out.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (extension != ".png")
      throw ResultError("--out " + job.out.string() + ": render writes PNG images; name the file .png");
  }
  // Load everything first: a bad frame fails before any file is written, and one colour scale
  // and one camera framing hold for the whole sequence.
  const TriangleMesh rest = load_rest(index);
  std::vector<Tet> tets;
  if (job.strain) {
    tets = load_tets(index);
    if (tets.empty()) {
      throw ResultError(index.dir.string() + ": no template/volume.ele, so strain/NNNNNN.csv cannot be mapped onto "
                        "the surface. Colour by deflection, or re-run `stickbend process`.");
    }
  }
  std::vector<LoadedFrame> frames;
  Bounds bounds;
  SceneOptions scene;
  scene.colour = job.strain ? ColourBy::strain : ColourBy::deflection;
  scene.ghost = job.ghost;
  scene.cloud = job.cloud;
  scene.curve = job.curve;
  for (const std::size_t i : positions) {
    frames.push_back(load_deflected_frame(index, i, rest, tets));
    const LoadedFrame& f = frames.back();
    if (job.cloud && !f.cloud_error.empty())
      throw ResultError(f.cloud_error + " (asked for by --cloud; render without it, or re-run `stickbend process`)");
    if (job.strain && f.strain.empty()) {
      throw ResultError(f.strain_error.empty() ? (index.dir / "strain" / frame_file_name(f.frame, ".csv")).string() +
                                                     ": missing; colour by deflection, or re-run `stickbend process`."
                                               : f.strain_error);
    }
    bounds.add(f.mesh);
    scene.max_deflection = std::max(scene.max_deflection, f.max_deflection);
    scene.max_strain = std::max(scene.max_strain, f.max_strain);
  }
  const LegendScale legend = legend_scale(job.strain, scene.max_deflection, scene.max_strain);

  OffscreenOptions options;
  options.device = job.device;
  options.validation = job.validation;
  const auto renderer = OffscreenRenderer::create(options);
  RenderReport report;
  report.device_name = renderer->device_name();

  if (!job.frame) {
    clear_earlier_render(job.out, log);
    fs::create_directories(job.out);
  }
  if (job.frame && job.out.has_parent_path()) fs::create_directories(job.out.parent_path());
  cv::VideoWriter video;
  const fs::path video_path = job.out / "render.mp4";
  if (!job.frame && job.mp4) {
    video.open(video_path.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 30.0, cv::Size(job.width, job.height));
    if (!video.isOpened()) {
      report.mp4_problem = "this OpenCV build cannot encode MP4 (no FFmpeg/GStreamer writer for mp4v); the PNG frames are there";
    }
  }
  std::vector<double> times;
  const double aspect = static_cast<double>(job.width) / job.height;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double orbit_deg = 45.0 + 360.0 * static_cast<double>(k) / static_cast<double>(frames.size());
    const Camera camera = frame_camera(bounds, job.view, aspect, orbit_deg);
    RenderStats stats;
    cv::Mat image = renderer->render(make_scene(frames[k], scene), camera, job.width, job.height, &stats);
    times.push_back(stats.milliseconds);
    if (job.legend) draw_legend(image, legend.max_value, legend.title, legend.unit);
    const fs::path path = job.frame ? job.out : job.out / frame_file_name(frames[k].frame, ".png");
    write_png(path, image);
    if (video.isOpened()) video.write(image);
    ++report.frames_written;
  }
  if (video.isOpened()) {
    video.release();
    report.mp4_written = fs::exists(video_path) && fs::file_size(video_path) > 0;
    if (!report.mp4_written) report.mp4_problem = "OpenCV's VideoWriter opened " + video_path.string() + " but wrote nothing";
  }
  report.median_ms = times.empty() ? 0 : median(times);
  if (renderer->validation_error_count() > 0) {
    throw std::runtime_error("Vulkan validation reported errors while rendering:\n" + renderer->validation_messages());
  }
  log << "rendered " << report.frames_written << " frame(s) of " << index.dir.string() << " on " << report.device_name
      << " (median " << report.median_ms << " ms a frame at " << job.width << "x" << job.height << ") to "
      << job.out.string() << "\n";
  if (report.mp4_written) log << "video: " << video_path.string() << "\n";
  if (!report.mp4_problem.empty()) log << "no MP4: " << report.mp4_problem << "\n";
  return report;
}

}  // namespace sb::viewer
