#include "pipeline/process_shot.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "analysis/bend_angles.h"
#include "analysis/bend_peak.h"
#include "analysis/bend_plot.h"
#include "capture/shot.h"
#include "geometry/files.h"
#include "geometry/json_errors.h"
#include "geometry/mesh_io.h"
#include "geometry/stats.h"
#include "reconstruction/stereo.h"
#include "runtime/context.h"

namespace sb {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kResultVersion = 1;
// How far the motion mask looks for a readable frame to compare with (13 ms at 275 fps: the
// stick still moves against a static background; farther, a bad stretch fails its frames).
constexpr int kNeighbourReach = 4;

void write_text(const fs::path& path, const std::string& text) {
  write_file_atomically(path, [&](std::ostream& out) { out << text; }, false);
}

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

// A rigid pose as its 4x4 matrix, row by row (the ICP move a resumed run starts from).
json pose_json(const RigidPose& pose) {
  json rows = json::array();
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}
RigidPose pose_from_json(const json& rows) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = rows.at(static_cast<std::size_t>(r)).at(static_cast<std::size_t>(c)).get<double>();
  return RigidPose::from_matrix(m);
}

// Shaft tip deflection: distance of the curve at the shaft's end from the line through the
// curve's butt end along its tangent there (mm).
double tip_deflection_mm(const ShaftCurve& c, double shaft_length) {
  const Vec3 tangent = c.tangent(0).normalized();
  const Vec3 d = c.at(shaft_length) - c.at(0);
  return 1000 * (d - d.dot(tangent) * tangent).norm();
}


void write_tables(const fs::path& out, const std::vector<json>& frames) {
  std::ostringstream angles, markers, curves;
  angles << "frame,time_s,angle_ab_deg,angle_ac_deg,tip_deflection_mm,quality\n";
  markers << "frame,marker,x,y,z\n";
  curves << "frame,s_min,s_max,c0x,c0y,c0z,c1x,c1y,c1z,c2x,c2y,c2z,c3x,c3y,c3z,knot,jx,jy,jz\n";
  angles.precision(10);
  markers.precision(10);
  curves.precision(10);
  for (const json& f : frames) {
    if (!f.at("ok").get<bool>()) continue;
    const int k = f.at("frame").get<int>();
    angles << k << ',' << f.at("time_s").get<double>() << ',' << f.at("angle_ab_deg").get<double>() << ','
           << f.at("angle_ac_deg").get<double>() << ',' << f.at("tip_deflection_mm").get<double>() << ','
           // A frame resumed from a run before frames were assessed was never checked.
           << f.value("quality", "unchecked") << '\n';
    for (const auto& [name, p] : f.at("markers").items())
      markers << k << ',' << name << ',' << p[0].get<double>() << ',' << p[1].get<double>() << ','
              << p[2].get<double>() << '\n';
    const json& c = f.at("curve");
    curves << k << ',' << c.at("s_min").get<double>() << ',' << c.at("s_max").get<double>();
    for (const char* key : {"c0", "c1", "c2", "c3"})
      for (int j = 0; j < 3; ++j) curves << ',' << c.at(key)[static_cast<std::size_t>(j)].get<double>();
    // A record resumed from a run before the knot was fitted holds one cubic.
    curves << ',' << c.value("knot", 0.0);
    const json jump = c.value("jump", json::array({0.0, 0.0, 0.0}));
    for (int j = 0; j < 3; ++j) curves << ',' << jump[static_cast<std::size_t>(j)].get<double>();
    curves << '\n';
  }
  write_text(out / "angles.csv", angles.str());
  write_text(out / "markers.csv", markers.str());
  write_text(out / "curves.csv", curves.str());
}

// Per-stage medians and the angle maxima from the frame records into the summary and report.
void summarize(const std::vector<json>& frames, ProcessSummary& summary, json& report) {
  std::map<std::string, std::vector<double>> ms, gpu_ms;
  summary.frames = static_cast<int>(frames.size());
  summary.failed_frames = 0;
  summary.failures.clear();
  summary.doubts.clear();
  BendPeakWatch maxima;
  for (const json& f : frames) {
    const int k = f.at("frame").get<int>();
    if (!f.at("ok").get<bool>()) {
      ++summary.failed_frames;
      summary.failures.push_back("frame " + std::to_string(k) + ": " + f.at("failure").get<std::string>());
      maxima.add_failed(k);
      continue;
    }
    if (f.value("quality", "unchecked") == "doubtful") {
      std::string why;
      for (const json& reason : f.at("quality_reasons")) why += (why.empty() ? "" : "; ") + reason.get<std::string>();
      summary.doubts[k] = why;
    }
    for (const auto& [stage, value] : f.at("ms").items()) ms[stage].push_back(value.get<double>());
    for (const auto& [stage, value] : f.at("gpu_ms").items()) gpu_ms[stage].push_back(value.get<double>());
    maxima.add(k, f.at("angle_ab_deg").get<double>(), f.at("angle_ac_deg").get<double>());
  }
  const BendPeak& peak = maxima.peak();
  summary.max_angle_ab_deg = peak.angle_ab_deg;
  summary.max_angle_ac_deg = peak.angle_ac_deg;
  summary.max_angle_ab_frame = peak.frame_ab;
  summary.max_angle_ac_frame = peak.frame_ac;
  summary.peak_may_be_in_failed_frames = maxima.failed_frames_that_may_hold_the_peak();
  summary.median_ms.clear();
  json median_ms = json::object(), median_gpu_ms = json::object();
  for (const auto& [stage, values] : ms) median_ms[stage] = summary.median_ms[stage] = median(values);
  for (const auto& [stage, values] : gpu_ms) median_gpu_ms[stage] = median(values);
  report["median_ms"] = median_ms;
  report["median_gpu_ms"] = median_gpu_ms;
  report["frames_processed"] = summary.frames;
  report["failed_frames"] = summary.failed_frames;
  report["doubtful_frames"] = summary.doubts.size();
  report["max_angle_ab_deg"] = summary.max_angle_ab_deg;
  report["max_angle_ab_frame"] = summary.max_angle_ab_frame;
  report["max_angle_ac_deg"] = summary.max_angle_ac_deg;
  report["max_angle_ac_frame"] = summary.max_angle_ac_frame;
  report["peak_may_be_in_failed_frames"] = summary.peak_may_be_in_failed_frames;
}

// `assessment`: a good frame's rating (a failed frame's is failed, its reason its failure).
json frame_json(int frame, double time_s, const FrameResult& r, const FrameAssessment& assessment) {
  json f = {{"frame", frame},
            {"time_s", time_s},
            {"ok", r.ok},
            {"failure", r.failure},
            {"global_alignment", r.global_alignment},
            {"stereo_points", r.stereo_points},
            {"stereo_rect", {r.stereo_rect.x, r.stereo_rect.y, r.stereo_rect.width, r.stereo_rect.height}},
            {"stereo_min_disparity", r.stereo_min_disparity},
            {"stereo_disparities", r.stereo_disparities},
            {"moving_points", r.moving_points},
            {"points_kept", r.kept_points},
            {"icp_fitness", r.icp_fitness},
            {"icp_rmse_mm", 1000 * r.icp_rmse},
            {"icp_iterations", r.icp_iterations},
            {"bend_scale", r.bend_scale},
            {"shaft_covered", r.shaft_covered},
            {"medial_slices", r.medial_slices},
            {"ransac_inliers", r.ransac_inliers},
            {"curve_rmse_mm", 1000 * r.curve_rmse},
            {"fem_iterations", r.fem_iterations},
            {"fem_linear_iterations", r.fem_linear_iterations},
            {"fem_residual", r.fem_residual},
            {"fem_converged", r.fem_converged},
            {"fem_cpu_fallbacks", r.fem_cpu_fallbacks},
            {"final_alignment_fitness", r.final_fitness},
            {"quality", r.ok ? to_string(assessment.quality) : "failed"},
            {"quality_reasons", r.ok ? assessment.reasons : std::vector<std::string>{r.failure}},
            {"checks",
             {{"curve_coverage", r.checks.curve_coverage},
              {"curve_length_ratio", r.checks.curve_length_ratio},
              {"line_residual_mm", r.checks.line_residual_mm},
              {"last_pass_change_mm", r.checks.last_pass_change_mm},
              {"blade_drop_mm", r.checks.blade_drop_mm},
              {"pose_jump_mm", r.checks.pose_jump_mm},
              {"shaft_thirds_covered", r.checks.shaft_thirds_covered},
              {"blade_covered", r.checks.blade_covered},
              {"bend_rate_deg_s", r.checks.bend_rate_deg_s},
              {"covered_start_fitness", r.checks.covered_start_fitness}}},
            {"ms", r.ms},
            {"gpu_ms", r.gpu_ms},
            {"gpu_counters", r.gpu_counters}};
  return f;
}

// Swapped cameras (shot.json, the folders, import's --left/--right) still give plausible clouds
// and angles: judged once, on the first readable pairs of the run that give a verdict.
void check_camera_order(const Shot& shot, const PairReader& read, int first, int end) {
  const StereoRectification rectification = make_rectification(shot.calibration);
  constexpr int kTries = 3;
  for (int k = first, tried = 0; k < end && tried < kTries; ++k) {
    if (!shot.frames[static_cast<std::size_t>(k)].usable()) continue;
    StereoPair pair;
    try {
      pair = read(k);
    } catch (const FrameError&) {
      continue;
    }
    ++tried;
    const StereoOrderCheck check = check_stereo_order(rectification, pair.left, pair.right);
    if (!check.problem.empty())
      throw FileError(shot.dir, "frame " + std::to_string(k) + ": " + check.problem +
                                    ". Check the cameras in shot.json and their image folders (or import's "
                                    "--left and --right) against the calibration");
    if (check.decided) return;
  }
}

// --out must name a directory of its own: not empty, not the shot nor inside it (a result
// there would mix with the shot's files and be copied or deleted with it).
void check_result_directory(const fs::path& out, const fs::path& shot_dir) {
  if (out.empty() || out.string().find_first_not_of(" \t\n") == std::string::npos)
    throw FileError(out, "an empty path is no result directory: give --out a directory");
  const fs::path shot = fs::weakly_canonical(fs::absolute(shot_dir));
  const fs::path result = fs::weakly_canonical(fs::absolute(out));
  const auto [s, r] = std::mismatch(shot.begin(), shot.end(), result.begin(), result.end());
  if (s == shot.end())
    throw FileError(out, "is the shot directory or inside it (" + shot.string() + "): choose an --out outside the shot");
  // Only a result's own entries may be there already (an earlier or interrupted run of process).
  if (!fs::is_directory(out)) {
    if (fs::exists(out)) throw FileError(out, "exists and is not a directory: choose another --out");
    return;
  }
  static const std::set<std::string> own = {"meshes", "clouds", "strain", "template", "report.json", "angles.csv",
                                            "markers.csv", "curves.csv", "bend.png", "eval.json"};
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (!own.count(name) && name.find(".partial-") == std::string::npos)
      throw FileError(out, "holds " + name + ", which is no part of a result: choose a new or empty --out");
  }
}

// A result may only be resumed by the run that made it: the same shot, frame range, template
// and every setting that changes a frame (`settings`, as report.json records them; a run made
// before a setting was recorded has none to compare).
void check_same_run(const json& old, const fs::path& report_path, const fs::path& out, const fs::path& shot_dir,
                    int first, int end, const StickTemplate& stick, const json& settings) {
  const auto refuse = [&](const std::string& why) {
    throw FileError(report_path, "cannot resume: " + why + "; process into another --out to start afresh");
  };
  const std::string shot = fs::weakly_canonical(fs::absolute(shot_dir)).string();
  const std::string old_shot = old.value("shot", "");
  if (old_shot.empty() || fs::weakly_canonical(fs::path(old_shot)).string() != shot)
    refuse("the run was of the shot " + old_shot + ", not " + shot);
  const json range = old.value("frame_range", json::array());
  const bool has_range = range.is_array() && range.size() == 2 && range[0].is_number_integer() && range[1].is_number_integer();
  if (!has_range || range[0].get<int>() != first || range[1].get<int>() != end)
    refuse("the run was of frames " +
           (has_range ? std::to_string(range[0].get<int>()) + ":" + std::to_string(range[1].get<int>())
                      : std::string("(unknown)")) +
           ", this one of " + std::to_string(first) + ":" + std::to_string(end) +
           " (give the same --frames to resume it)");
  if (old.value("template_vertices", std::size_t{0}) != stick.surface.vertices.size())
    refuse("the run was made with another template");
  // Another stereo matcher, bend solver, weight or RANSAC draw would mix two runs' frames.
  for (const auto& [name, value] : settings.items())
    if (const auto it = old.find(name); it != old.end() && *it != value)
      refuse("the run was made with " + name + " " + it->dump() + ", this one with " + value.dump() +
             " (give the same options to resume it)");
  if (fs::exists(out / "template")) {
    const StickTemplate used = load_template(out / "template");
    bool same = used.surface.triangles == stick.surface.triangles;
    for (std::size_t i = 0; same && i < stick.surface.vertices.size(); ++i)
      same = (used.surface.vertices[i] - stick.surface.vertices[i]).norm() < 1e-9;
    if (!same) refuse("the run was made with another template (" + (out / "template").string() + " differs)");
  }
}

}  // namespace

std::vector<MarkerFrame> read_marker_frames(const fs::path& path, std::size_t vertex_count) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot be read");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {
    throw FileError(path, json_problem(e));
  }
  if (!j.contains("markers") || !j["markers"].is_array() || j["markers"].size() < 3)
    throw FileError(path, "needs \"markers\": a list of at least three marker frames (A, B, C)");
  std::vector<MarkerFrame> frames;
  for (const json& m : j["markers"]) {
    MarkerFrame f;
    if (!m.contains("name") || !m["name"].is_string() || !m.contains("vertices") || !m["vertices"].is_array() ||
        m["vertices"].size() != 3)
      throw FileError(path, "each marker frame needs \"name\" and \"vertices\": [origin, along, side]");
    f.name = m["name"].get<std::string>();
    for (std::size_t k = 0; k < 3; ++k) {
      if (!m["vertices"][k].is_number_integer()) throw FileError(path, "marker " + f.name + ": vertices must be integers");
      const auto v = m["vertices"][k].get<std::int64_t>();
      if (v < 0 || static_cast<std::size_t>(v) >= vertex_count)
        throw FileError(path, "marker " + f.name + ": vertex " + std::to_string(v) + " is not in the template (" +
                                  std::to_string(vertex_count) + " vertices)");
      f.vertices[k] = static_cast<std::int32_t>(v);
    }
    frames.push_back(f);
  }
  return frames;
}

std::unique_ptr<gpu::Context> open_gpu_backend_device(const std::string& name_filter) {
  gpu::DeviceOptions device;
  device.name_filter = name_filter;
  try {
    return gpu::Context::create(device);
  } catch (const gpu::NoDeviceError& e) {
    throw std::runtime_error(std::string(e.what()) + " (the cpu backend needs no GPU: --backend cpu)");
  }
}

ProcessSummary process_shot(const fs::path& shot_dir, const StickTemplate& stick, const fs::path& out,
                            const ProcessOptions& options) {
  const Shot shot = open_shot(shot_dir);
  return process_shot(shot, [&shot](int k) { return read_stereo_pair(shot, k); }, stick, out, options);
}

ProcessSummary process_shot(const Shot& shot, const PairReader& read, const StickTemplate& template_in,
                            const fs::path& out, const ProcessOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path& shot_dir = shot.dir;
  check_result_directory(out, shot_dir);
  const int frame_count = static_cast<int>(shot.frames.size());
  const fs::path report_path = out / "report.json";
  std::optional<json> old;  // the interrupted run's report
  if (fs::exists(report_path)) {
    if (!options.resume)
      throw FileError(out, "already holds a result (report.json); pass --resume to continue it or choose another --out");
    std::ifstream in(report_path);
    try {
      old = json::parse(in);
    } catch (const json::exception& e) {
      throw FileError(report_path, json_problem(e) + " (cannot resume)");
    }
  }
  int first = options.first_frame;
  int end = options.end_frame < 0 ? frame_count : options.end_frame;
  // Resumed without a range of its own: the interrupted run's (live processes from the trigger on).
  const json old_range = old ? old->value("frame_range", json()) : json();
  if (options.first_frame == 0 && options.end_frame < 0 && old_range.is_array() && old_range.size() == 2 &&
      old_range[0].is_number_integer() && old_range[1].is_number_integer()) {
    first = old_range[0].get<int>();
    end = old_range[1].get<int>();
  }
  const std::string range = "frame range " + std::to_string(first) + ":" + std::to_string(end);
  if (first >= end)
    throw std::invalid_argument(range + " is empty: give FIRST:END with FIRST < END (END is not processed), "
                                "within the shot's " + std::to_string(frame_count) + " frames");
  if (first < 0 || end > frame_count)
    throw std::invalid_argument(range + " is not within the shot's " + std::to_string(frame_count) + " frames (0:" +
                                std::to_string(frame_count) + ")");
  StickTemplate stick = template_in;
  if (options.markers) {
    stick.labels.markers = read_marker_frames(*options.markers, stick.surface.vertices.size());
    // The template passed its check when it was loaded: what fails now is the markers'.
    if (const TemplateCheck check = check_template(stick); !check.ok)
      throw FileError(*options.markers, "does not fit the template: " + check.summary());
  }

  std::unique_ptr<gpu::Context> own_context;
  gpu::Context* context = options.context;
  if (options.backend == Backend::gpu && context == nullptr) {
    own_context = open_gpu_backend_device(options.device);
    context = own_context.get();
  }
  FramePipeline pipeline(stick, shot.calibration, options.backend, context, options.pipeline);
  check_camera_order(shot, read, first, end);

  ProcessSummary summary;
  summary.backend = to_string(options.backend);
  summary.device = context ? context->device_name() : "cpu";
  summary.bend_solver = pipeline.bend_solver_name();
  summary.stereo = pipeline.stereo_name();
  // What changes a frame's numbers, recorded in report.json and checked by --resume.
  const json settings = {{"backend", summary.backend},
                         {"bend_solver", summary.bend_solver},
                         {"stereo", summary.stereo},
                         {"curve_seed", options.pipeline.curve.seed},
                         {"line_weight_n_per_m", options.pipeline.weights.line},
                         {"blade_weight_n_per_m", options.pipeline.weights.blade},
                         {"final_alignment", options.pipeline.final_alignment}};

  // The result directory: a new one, or the one an interrupted run left (--resume); one writer.
  const DirectoryLock lock(out);
  std::vector<json> frames;
  Track track;
  // The last good frame's time and angles, which a frame's bend rate is measured from.
  struct LastBend {
    double time_s = 0;
    BendAngles angles;
  };
  std::optional<LastBend> last_bend;
  int resume_from = first;
  if (old) {
    check_same_run(*old, report_path, out, shot_dir, first, end, stick, settings);
    for (const json& f : old->at("frames")) {
      const int k = f.at("frame").get<int>();
      if (k < first || k >= end) throw FileError(report_path, "cannot resume: it lists frame " + std::to_string(k) +
                                                                  ", outside its own frame range");
      frames.push_back(f);
      resume_from = std::max(resume_from, k + 1);
      if (f.at("ok").get<bool>()) {
        const fs::path mesh_path = out / "meshes" / frame_file_name(k, ".ply");
        // The frames after a damaged mesh follow it, so the run cannot go on from there.
        const std::string restart = "; this result cannot be resumed: run again without --resume into a new --out";
        TriangleMesh mesh;
        try {
          mesh = read_triangle_mesh(mesh_path);
        } catch (const std::exception& e) {
          throw std::runtime_error(std::string(e.what()) + restart);
        }
        if (mesh.vertices.size() != stick.surface.vertices.size())
          throw FileError(mesh_path, "does not match the template" + restart);
        track.good(mesh.vertices, pose_from_json(f.at("motion")));
        last_bend = LastBend{f.at("time_s").get<double>(), {f.at("angle_ab_deg").get<double>(), f.at("angle_ac_deg").get<double>()}};
      } else {
        track.lost();
      }
    }
    summary.resumed_frames = static_cast<int>(frames.size());
  }
  for (const char* sub : {"meshes", "clouds", "strain"}) fs::create_directories(out / sub);
  if (!fs::exists(out / "template")) save_template(out / "template", stick);

  json report = {{"format", "stickbend-result"},
                 {"version", kResultVersion},
                 {"complete", false},
                 {"shot", fs::absolute(shot_dir).string()},
                 {"shot_id", shot_identity(shot)},
                 {"device", summary.device},
                 {"template_vertices", stick.surface.vertices.size()},
                 {"template_tets", stick.volume.tets.size()},
                 {"frame_range", {first, end}},
                 {"markers", json::array()},
                 {"labels", shot.info.labels}};
  for (const MarkerFrame& m : stick.labels.markers) report["markers"].push_back({{"name", m.name}, {"vertices", m.vertices}});
  report.update(settings);

  const auto time_of = [&](int k) {
    const FrameRecord& a = shot.frames[static_cast<std::size_t>(first)];
    const FrameRecord& b = shot.frames[static_cast<std::size_t>(k)];
    return (a.t0_ns > 0 && b.t0_ns > a.t0_ns) ? 1e-9 * static_cast<double>(b.t0_ns - a.t0_ns)
                                               : (k - first) / shot.info.fps;
  };
  const auto save_report = [&](bool complete) {
    summarize(frames, summary, report);
    report["complete"] = complete;
    report["frames"] = frames;
    write_text(report_path, report.dump(1));
  };
  // Camera 0's image of frame k for the motion mask, or empty where it cannot be read.
  const auto left_of = [&](int k) -> cv::Mat {
    if (k < 0 || k >= frame_count || !shot.frames[static_cast<std::size_t>(k)].usable()) return {};
    try {
      cv::Mat left = to_mono(read(k).left);
      return is_blank(left) ? cv::Mat() : left;
    } catch (const FrameError&) {
      return {};
    }
  };

  const int total = end - first;
  // The run's range is on disk before its first frame: a run stopped then resumes the same.
  if (!old) save_report(false);
  cv::Mat previous_left = left_of(resume_from - 1);
  for (int k = resume_from; k < end; ++k) {
    if (options.cancel && options.cancel->load())
      throw Cancelled("cancelled after " + std::to_string(k - first) + " of " + std::to_string(total) +
                      " frames; --resume continues it");
    ProcessedFrame done;
    done.frame = k;
    StereoPair pair;
    std::string skip;
    if (!shot.frames[static_cast<std::size_t>(k)].usable()) {
      const std::string lost = shot.missing_images(k);
      skip = shot.frames[static_cast<std::size_t>(k)].dropped ? "frame: dropped in capture"
             : lost.empty()                                   ? "frame: an image was missing when the shot was opened"
                                                              : "frame: " + lost;
    } else {
      try {
        pair = read(k);
      } catch (const FrameError& e) {
        skip = std::string("frame: ") + e.what();
      }
    }
    if (!skip.empty()) {
      FrameResult skipped;
      skipped.failure = skip;
      done.failure = skip;
      frames.push_back(frame_json(k, time_of(k), skipped, {}));
      previous_left = cv::Mat();
      track.lost();
    } else {
      const cv::Mat left = to_mono(pair.left);
      cv::Mat neighbour = previous_left;
      // After a frame that could not be read: the nearest readable frame on either side.
      for (int d = 1; neighbour.empty() && d <= kNeighbourReach; ++d) {
        neighbour = left_of(k + d);
        if (neighbour.empty()) neighbour = left_of(k - d);
      }
      FrameResult r;
      if (neighbour.empty()) {
        r.failure = "motion mask: no neighbouring frame to compare with";
      } else {
        r = pipeline.run(left, pair.right, neighbour, track);
      }
      BendAngles angles;
      if (r.ok) {
        angles = bend_angles(stick, r.positions);
        if (last_bend) {
          const double dt = time_of(k) - last_bend->time_s;
          const double turn = std::max(std::abs(angles.ab_deg - last_bend->angles.ab_deg),
                                       std::abs(angles.ac_deg - last_bend->angles.ac_deg));
          if (dt > 0) r.checks.bend_rate_deg_s = turn / dt;
        }
        last_bend = LastBend{time_of(k), angles};
        done.assessment = assess_frame(r.checks, options.quality);
      }
      json f = frame_json(k, time_of(k), r, done.assessment);
      if (r.ok) {
        write_triangle_mesh(out / "meshes" / frame_file_name(k, ".ply"), {r.positions, stick.surface.triangles});
        write_point_cloud(out / "clouds" / frame_file_name(k, ".ply"), r.cloud);
        std::ostringstream strain;
        strain.precision(8);
        strain << "tet,strain\n";
        for (std::size_t t = 0; t < r.tet_strain.size(); ++t) strain << t << ',' << r.tet_strain[t] << '\n';
        write_text(out / "strain" / frame_file_name(k, ".csv"), strain.str());
        f["angle_ab_deg"] = done.angle_ab_deg = angles.ab_deg;
        f["angle_ac_deg"] = done.angle_ac_deg = angles.ac_deg;
        f["tip_deflection_mm"] = tip_deflection_mm(r.curve, stick.labels.shaft_length);
        json markers = json::object();
        for (const MarkerFrame& m : stick.labels.markers)
          markers[m.name] = vec_json(r.positions[static_cast<std::size_t>(m.vertices[0])]);
        f["markers"] = markers;
        f["motion"] = pose_json(r.motion);
        f["curve"] = {{"s_min", r.curve.s_min}, {"s_max", r.curve.s_max}, {"c0", vec_json(r.curve.c[0])},
                      {"c1", vec_json(r.curve.c[1])}, {"c2", vec_json(r.curve.c[2])}, {"c3", vec_json(r.curve.c[3])},
                      {"knot", r.curve.knot},         {"jump", vec_json(r.curve.jump)}};
      }
      done.ok = r.ok;
      done.failure = r.failure;
      done.ms = r.ms.count("total") ? r.ms.at("total") : 0;
      track.advance(r);
      if (r.ok) done.positions = &track.shape;  // outlives r, until the next frame
      frames.push_back(f);
      previous_left = is_blank(left) ? cv::Mat() : left;  // a blank frame is no neighbour: all would move
    }
    write_tables(out, frames);
    save_report(false);
    if (options.frame_done) options.frame_done(done);
    if (options.progress) options.progress(k - first + 1, total);
  }

  std::vector<BendSample> samples;
  for (const json& f : frames)
    if (f.at("ok").get<bool>())
      samples.push_back({f.at("frame").get<int>(), f.at("time_s").get<double>(), f.at("angle_ab_deg").get<double>(),
                         f.at("angle_ac_deg").get<double>(), f.value("quality", "unchecked") == "doubtful"});
  write_bend_plot(out / "bend.png", samples);
  save_report(true);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace sb
