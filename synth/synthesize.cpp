#include "synth/synthesize.h"

#include "analysis/bend_angles.h"
#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "stick_template/procedural.h"
#include "synth/rink_scene.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace sb::synth {

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

StickTemplate load_or_build_template(const SynthOptions& options) {
  if (options.template_dir) return load_template(*options.template_dir);
  return build_template(make_procedural_stick(StickParams{})).stick;
}

std::uint64_t frame_seed(std::uint64_t seed, int frame, int camera) {
  return seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(frame) * 2 + static_cast<std::uint64_t>(camera) + 1;
}

}  // namespace

int peak_frame(const ShotPreset& preset, int frames) {
  return static_cast<int>(std::lround(preset.peak_at * (frames - 1)));
}

int peak_frame(const SynthOptions& options) {
  return options.peak_frame.value_or(peak_frame(shot_preset(options.preset), options.frames));
}

bool starts_straight(const ShotPreset& preset, int peak, double fps) { return peak >= preset.rise_s * fps; }

int frames_to_start_straight(const ShotPreset& preset, double fps) {
  int frames = 2;
  while (!starts_straight(preset, peak_frame(preset, frames), fps)) ++frames;
  return frames;
}

std::string bent_start_problem(const SynthOptions& options) {
  const ShotPreset preset = shot_preset(options.preset);
  const double fps = options.rig.fps;
  if (starts_straight(preset, peak_frame(options), fps)) return "";
  const std::string rise = std::to_string(static_cast<int>(std::ceil(preset.rise_s * fps)));
  if (options.peak_frame)
    return "a bend peaking at frame " + std::to_string(*options.peak_frame) + " starts before the shot (the " +
           options.preset + " rises over " + rise +
           " frames), and the first frame's alignment needs a straight stick: use --peak-frame " + rise + " or more";
  return "a " + std::to_string(options.frames) + "-frame " + options.preset + " starts already bent (its bend peaks at " +
         std::to_string(std::lround(100 * preset.peak_at)) +
         "% of the shot), and the first frame's alignment needs a straight stick: use --frames " +
         std::to_string(frames_to_start_straight(preset, fps)) + " or more, or --peak-frame " + rise +
         " for the rise alone";
}

SynthReport synthesize_shot(const SynthOptions& options, const fs::path& out) {
  const auto start = std::chrono::steady_clock::now();
  if (options.frames < 1 || options.frames > 100000) throw std::invalid_argument("synth: --frames must be 1 to 100000");
  if (options.noise_sigma < 0 || options.samples_per_pixel < 1 || options.exposure_s < 0 ||
      options.exposure_s > 1 / options.rig.fps) {
    throw std::invalid_argument("synth: noise must be >= 0, samples per pixel >= 1 and the exposure within one frame period");
  }
  if (options.peak_frame && std::abs(*options.peak_frame) > 200000)
    throw std::invalid_argument("synth: the peak frame must be within 200000 frames of the shot's first");
  ShotPreset preset = shot_preset(options.preset);
  if (options.bend_model) preset.bend_model = *options.bend_model;
  const StickTemplate stick = load_or_build_template(options);
  const RinkScene scene(stick, preset);
  const StereoRig rig = make_stereo_rig(options.rig, scene.aim_point());
  const RigidPose world_to_cam0 = rig.camera0.world_to_camera;

  ShotInfo info;
  info.fps = options.rig.fps;
  info.width = options.rig.width;
  info.height = options.rig.height;
  info.pixel_format = PixelFormat::mono8;
  info.labels = options.labels;
  info.labels.emplace("preset", options.preset);
  info.extra["template"] = "truth/template";
  info.extra["synthetic"] = {{"preset", options.preset}, {"bend_model", to_string(preset.bend_model)}, {"seed", options.seed},
                             {"noise_sigma", options.noise_sigma},
                             {"samples_per_pixel", options.samples_per_pixel}, {"exposure_s", options.exposure_s},
                             {"peak_frame", peak_frame(options)},
                             {"rig", to_json(options.rig)}};
  ShotWriter writer(out, info, rig.calibration, options.force);
  const fs::path truth = writer.staging_dir() / "truth";
  fs::create_directories(truth / "meshes");
  save_template(truth / "template", stick);

  SynthReport report;
  report.frames = options.frames;
  report.template_vertices = static_cast<int>(stick.surface.vertices.size());
  const int peak = peak_frame(options);
  std::ofstream angles(truth / "angles.csv"), poses(truth / "poses.csv");
  angles << "frame,angle_ab_deg,angle_ac_deg\n";
  poses << "frame,r00,r01,r02,t0,r10,r11,r12,t1,r20,r21,r22,t2\n";
  angles.precision(10);
  poses.precision(12);

  RayRenderer renderer;
  for (int f = 0; f < options.frames; ++f) {
    const double t = (f - peak) / options.rig.fps;
    const SceneFrame frame = scene.frame_at(t);
    const auto render_start = std::chrono::steady_clock::now();
    // Without blur one instant with all samples; with blur one sample at each of several
    // instants across the exposure, averaged before the sensor adds its noise.
    const bool blur = options.exposure_s > 0;
    const int instants = blur ? options.samples_per_pixel : 1;
    cv::Mat radiance[2], labels[2];
    for (int k = 0; k < instants; ++k) {
      const SceneFrame moment = blur ? scene.frame_at(t + options.exposure_s * ((k + 0.5) / instants - 0.5)) : frame;
      const std::vector<RenderMesh> meshes = scene.render_meshes(moment);
      renderer.set_scene(meshes);
      for (int cam = 0; cam < 2; ++cam) {
        RenderOptions ro;
        ro.samples_per_pixel = blur ? 1 : options.samples_per_pixel;
        ro.seed = frame_seed(options.seed, f, cam) + static_cast<std::uint64_t>(k) * 0x100000001ull;
        RadianceView view = renderer.render_radiance(cam == 0 ? rig.camera0 : rig.camera1, ro, options.threads);
        if (k == 0) radiance[cam] = view.radiance / instants;
        else radiance[cam] += view.radiance / instants;
        if (k == instants / 2) labels[cam] = view.labels;
      }
    }
    StereoPair pair;
    for (int cam = 0; cam < 2; ++cam) {
      report.stick_pixels[cam].push_back(cv::countNonZero(labels[cam] == kStick));
      (cam == 0 ? pair.left : pair.right) = to_sensor_image(radiance[cam], options.noise_sigma, frame_seed(options.seed, f, cam));
    }
    report.render_seconds += seconds_since(render_start);
    const auto t0_ns = static_cast<std::int64_t>(std::llround(f * 1e9 / options.rig.fps));
    writer.write_frame(pair, t0_ns, t0_ns + 40, false);  // a hardware trigger: tens of ns apart

    TriangleMesh truth_mesh = frame.stick;
    for (Vec3& v : truth_mesh.vertices) v = world_to_cam0.apply(v);
    write_triangle_mesh(truth / "meshes" / frame_file_name(f, ".ply"), truth_mesh);
    const BendAngles truth_angles = bend_angles(stick, truth_mesh.vertices);
    const double ab = truth_angles.ab_deg, ac = truth_angles.ac_deg;
    angles << f << ',' << ab << ',' << ac << '\n';
    const Eigen::Matrix4d m = (world_to_cam0 * frame.stick_to_world).matrix();
    poses << f;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) poses << ',' << m(r, c);
    poses << '\n';
    report.max_angle_ab_deg = std::max(report.max_angle_ab_deg, ab);
    if (ac > report.max_angle_ac_deg) {
      report.max_angle_ac_deg = ac;
      report.max_angle_ac_frame = f;
    }
    if (options.progress) options.progress(f + 1, options.frames);
  }
  angles.close();
  poses.close();
  if (!angles || !poses) throw FileError(truth, "cannot write angles.csv or poses.csv (disk full?)");
  writer.finish();
  report.shot_dir = out;
  report.total_seconds = seconds_since(start);
  return report;
}

}  // namespace sb::synth
