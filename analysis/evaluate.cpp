#include "analysis/evaluate.h"

#include "analysis/bend_angles.h"
#include "capture/shot.h"
#include "geometry/json_errors.h"
#include "geometry/mesh_io.h"
#include "geometry/stats.h"
#include "stick_template/stick_template.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <fstream>
#include <map>

namespace sb {

namespace fs = std::filesystem;

namespace {

std::vector<BendAngles> read_truth_angles(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "missing (a synthetic shot has truth/angles.csv)");
  std::string line;
  std::getline(in, line);
  std::vector<BendAngles> angles;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    int frame = 0;
    BendAngles a;
    if (std::sscanf(line.c_str(), "%d,%lf,%lf", &frame, &a.ab_deg, &a.ac_deg) != 3 ||
        frame != static_cast<int>(angles.size())) {
      throw FileError(path, "line " + std::to_string(line_no) + " is malformed: '" + line + "'");
    }
    angles.push_back(a);
  }
  return angles;
}

struct ErrorStats {
  double rms_mm = 0, max_mm = 0;
};

ErrorStats vertex_errors(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const std::vector<std::int32_t>& which) {
  ErrorStats s;
  if (which.empty()) return s;
  double sum = 0;
  for (std::int32_t v : which) {
    const double e = (a[static_cast<std::size_t>(v)] - b[static_cast<std::size_t>(v)]).norm() * 1000;
    sum += e * e;
    s.max_mm = std::max(s.max_mm, e);
  }
  s.rms_mm = std::sqrt(sum / static_cast<double>(which.size()));
  return s;
}

}  // namespace

ShotEvaluation evaluate_reconstruction(const fs::path& out, const fs::path& shot_dir) {
  const Shot shot = open_shot(shot_dir);
  const fs::path truth = shot_dir / "truth";
  const StickTemplate stick = load_template(truth / "template");
  const std::vector<BendAngles> truth_angles = read_truth_angles(truth / "angles.csv");
  if (static_cast<int>(truth_angles.size()) != shot.info.frame_count) {
    throw FileError(truth / "angles.csv", "has " + std::to_string(truth_angles.size()) + " frames, the shot " +
                                              std::to_string(shot.info.frame_count));
  }
  if (!fs::is_directory(out / "meshes")) throw FileError(out, "has no meshes/ directory: not a process output");

  std::map<int, std::string> quality;
  ShotEvaluation e;
  e.end_frame = shot.info.frame_count;
  if (std::ifstream report{out / "report.json"}) {
    const fs::path report_path = out / "report.json";
    try {
      const nlohmann::json parsed = nlohmann::json::parse(report);
      int last_listed = -1;
      for (const nlohmann::json& f : parsed.at("frames")) {
        quality[f.at("frame").get<int>()] = f.value("quality", "unchecked");
        last_listed = std::max(last_listed, f.at("frame").get<int>());
      }
      // A result of another shot would be measured against the wrong truth. A run before the
      // identity was recorded is checked against the shot it names, where that is still there.
      std::string id = parsed.value("shot_id", "");
      const fs::path made_from = parsed.value("shot", std::string());
      if (id.empty() && !made_from.empty() && fs::exists(made_from / "shot.json")) id = shot_identity(open_shot(made_from));
      if (!id.empty() && id != shot_identity(shot))
        throw FileError(report_path, "is the result of another shot (" + made_from.string() + ") than --truth " +
                                         shot_dir.string());
      // Only the frames the run was asked for, and of an interrupted run those it reached.
      if (const nlohmann::json range = parsed.value("frame_range", nlohmann::json()); range.is_array() && range.size() == 2) {
        e.first_frame = range[0].get<int>();
        e.end_frame = range[1].get<int>();
        if (e.first_frame < 0 || e.first_frame >= e.end_frame || e.end_frame > shot.info.frame_count)
          throw FileError(report_path, "covers frames " + std::to_string(e.first_frame) + ":" +
                                           std::to_string(e.end_frame) + ", but the truth's shot has " +
                                           std::to_string(shot.info.frame_count) + " (another shot?)");
      }
      e.complete = parsed.value("complete", true);
      if (!e.complete) e.end_frame = std::min(e.end_frame, last_listed + 1);
    } catch (const nlohmann::json::exception& ex) {
      throw FileError(report_path, "is not a process report: " + json_problem(ex));
    }
  }
  int good = 0;
  for (int f = e.first_frame; f < e.end_frame; ++f) {
    FrameEvaluation fe;
    fe.frame = f;
    fe.truth_angle_ab_deg = truth_angles[static_cast<std::size_t>(f)].ab_deg;
    fe.truth_angle_ac_deg = truth_angles[static_cast<std::size_t>(f)].ac_deg;
    e.truth_max_angle_ab_deg = std::max(e.truth_max_angle_ab_deg, fe.truth_angle_ab_deg);
    e.truth_max_angle_ac_deg = std::max(e.truth_max_angle_ac_deg, fe.truth_angle_ac_deg);
    const TriangleMesh truth_mesh = read_triangle_mesh(truth / "meshes" / frame_file_name(f, ".ply"));
    const fs::path mesh_path = out / "meshes" / frame_file_name(f, ".ply");
    try {
      if (!fs::exists(mesh_path)) throw std::runtime_error("no mesh (the frame failed or was skipped)");
      const TriangleMesh mesh = read_triangle_mesh(mesh_path);
      if (mesh.vertices.size() != truth_mesh.vertices.size() || mesh.triangles != truth_mesh.triangles) {
        throw std::runtime_error("mesh does not have the template's vertices and triangles");
      }
      const ErrorStats shaft = vertex_errors(mesh.vertices, truth_mesh.vertices, stick.labels.shaft_vertices);
      const ErrorStats blade = vertex_errors(mesh.vertices, truth_mesh.vertices, stick.labels.blade_vertices);
      fe.shaft_rms_mm = shaft.rms_mm;
      fe.shaft_max_mm = shaft.max_mm;
      fe.blade_rms_mm = blade.rms_mm;
      fe.blade_max_mm = blade.max_mm;
      const BendAngles a = bend_angles(stick, mesh.vertices);
      fe.angle_ab_deg = a.ab_deg;
      fe.angle_ac_deg = a.ac_deg;
      fe.angle_ab_error_deg = a.ab_deg - fe.truth_angle_ab_deg;
      fe.angle_ac_error_deg = a.ac_deg - fe.truth_angle_ac_deg;
      e.mean_shaft_rms_mm += fe.shaft_rms_mm;
      e.mean_blade_rms_mm += fe.blade_rms_mm;
      e.max_vertex_error_mm = std::max({e.max_vertex_error_mm, fe.shaft_max_mm, fe.blade_max_mm});
      e.max_angle_ab_deg = std::max(e.max_angle_ab_deg, a.ab_deg);
      e.max_angle_ac_deg = std::max(e.max_angle_ac_deg, a.ac_deg);
      if (fe.truth_angle_ac_deg < ShotEvaluation::kStraightDeg) {
        ++e.straight_frames;
        e.straight_mean_angle_ab_deg += a.ab_deg;
        e.straight_mean_angle_ac_deg += a.ac_deg;
      }
      const auto rated = quality.find(f);
      fe.quality = rated == quality.end() ? "unchecked" : rated->second;
      const double worst = std::max(std::abs(fe.angle_ab_error_deg), std::abs(fe.angle_ac_error_deg));
      if (fe.quality == "doubtful") {
        ++e.doubtful_frames;
        e.worst_doubtful_angle_error_deg = std::max(e.worst_doubtful_angle_error_deg, worst);
      } else {
        e.worst_ok_angle_error_deg = std::max(e.worst_ok_angle_error_deg, worst);
      }
      ++good;
    } catch (const std::exception& ex) {
      fe.failed = true;
      fe.failure = ex.what();
      ++e.failed_frames;
    }
    e.frames.push_back(fe);
  }
  if (good > 0) {
    e.mean_shaft_rms_mm /= good;
    e.mean_blade_rms_mm /= good;
  } else {  // nothing measured: no number that could pass for a measurement (null in JSON)
    e.mean_shaft_rms_mm = e.mean_blade_rms_mm = e.max_vertex_error_mm = std::nan("");
    e.max_angle_ab_deg = e.max_angle_ac_deg = std::nan("");
  }
  if (e.straight_frames > 0) {
    e.straight_mean_angle_ab_deg /= e.straight_frames;
    e.straight_mean_angle_ac_deg /= e.straight_frames;
  } else {
    e.straight_mean_angle_ab_deg = e.straight_mean_angle_ac_deg = std::nan("");
  }
  if (e.truth_max_angle_ab_deg > ShotEvaluation::kStraightDeg)
    for (const FrameEvaluation& fe : e.frames)
      if (!fe.failed && fe.truth_angle_ab_deg >= ShotEvaluation::kBentShare * e.truth_max_angle_ab_deg) {
        ++e.bent_frames;
        e.bent_mean_angle_ab_error_deg += fe.angle_ab_error_deg;
        e.bent_mean_angle_ac_error_deg += fe.angle_ac_error_deg;
      }
  if (e.bent_frames > 0) {
    e.bent_mean_angle_ab_error_deg /= e.bent_frames;
    e.bent_mean_angle_ac_error_deg /= e.bent_frames;
  } else {
    e.bent_mean_angle_ab_error_deg = e.bent_mean_angle_ac_error_deg = std::nan("");
  }
  e.max_angle_ab_error_deg = e.max_angle_ab_deg - e.truth_max_angle_ab_deg;
  e.max_angle_ac_error_deg = e.max_angle_ac_deg - e.truth_max_angle_ac_deg;
  return e;
}

nlohmann::json to_json(const ShotEvaluation& e) {
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameEvaluation& f : e.frames) {
    nlohmann::json j = {{"frame", f.frame}, {"failed", f.failed}, {"quality", f.failed ? "failed" : f.quality}};
    if (f.failed) {
      j["failure"] = f.failure;
    } else {
      j.update({{"shaft_rms_mm", f.shaft_rms_mm}, {"shaft_max_mm", f.shaft_max_mm}, {"blade_rms_mm", f.blade_rms_mm},
                {"blade_max_mm", f.blade_max_mm}, {"angle_ab_deg", f.angle_ab_deg}, {"angle_ac_deg", f.angle_ac_deg},
                {"angle_ab_error_deg", f.angle_ab_error_deg}, {"angle_ac_error_deg", f.angle_ac_error_deg}});
    }
    j.update({{"truth_angle_ab_deg", f.truth_angle_ab_deg}, {"truth_angle_ac_deg", f.truth_angle_ac_deg}});
    frames.push_back(j);
  }
  return {{"frames_evaluated", e.frames.size()},
          {"frame_range", {e.first_frame, e.end_frame}},
          {"complete", e.complete},
          {"failed_frames", e.failed_frames},
          {"doubtful_frames", e.doubtful_frames},
          {"worst_ok_angle_error_deg", e.worst_ok_angle_error_deg},
          {"worst_doubtful_angle_error_deg", e.worst_doubtful_angle_error_deg},
          {"mean_shaft_rms_mm", e.mean_shaft_rms_mm},
          {"mean_blade_rms_mm", e.mean_blade_rms_mm},
          {"max_vertex_error_mm", e.max_vertex_error_mm},
          {"max_angle_ab_deg", e.max_angle_ab_deg},
          {"truth_max_angle_ab_deg", e.truth_max_angle_ab_deg},
          {"max_angle_ab_error_deg", e.max_angle_ab_error_deg},
          {"max_angle_ac_deg", e.max_angle_ac_deg},
          {"truth_max_angle_ac_deg", e.truth_max_angle_ac_deg},
          {"max_angle_ac_error_deg", e.max_angle_ac_error_deg},
          {"straight_frames", e.straight_frames},
          {"straight_mean_angle_ab_deg", e.straight_mean_angle_ab_deg},
          {"straight_mean_angle_ac_deg", e.straight_mean_angle_ac_deg},
          {"bent_frames", e.bent_frames},
          {"bent_mean_angle_ab_error_deg", e.bent_mean_angle_ab_error_deg},
          {"bent_mean_angle_ac_error_deg", e.bent_mean_angle_ac_error_deg},
          {"frames", frames}};
}

BackendAgreement compare_backends(const ShotEvaluation& reference, const ShotEvaluation& other, double tolerance_deg) {
  BackendAgreement a;
  a.tolerance_deg = tolerance_deg;
  a.max_angle_ab_deg = std::abs(reference.max_angle_ab_deg - other.max_angle_ab_deg);
  a.max_angle_ac_deg = std::abs(reference.max_angle_ac_deg - other.max_angle_ac_deg);
  std::map<int, const FrameEvaluation*> by_frame;
  for (const FrameEvaluation& f : other.frames) by_frame[f.frame] = &f;
  std::vector<double> differences;
  for (const FrameEvaluation& r : reference.frames) {
    const auto it = by_frame.find(r.frame);
    const bool other_failed = it == by_frame.end() || it->second->failed;
    if (r.failed && other_failed) continue;
    if (r.failed != other_failed) {
      ++a.unmatched_frames;
      continue;
    }
    for (const double d : {std::abs(r.angle_ab_deg - it->second->angle_ab_deg), std::abs(r.angle_ac_deg - it->second->angle_ac_deg)}) {
      differences.push_back(d);
      if (d <= tolerance_deg) ++a.within;
      if (a.worst_frame < 0 || d > a.worst_deg) {
        a.worst_deg = d;
        a.worst_frame = r.frame;
      }
    }
  }
  a.angles = differences.size();
  if (!differences.empty()) a.median_deg = median(differences);  // else 0, as the other fields
  return a;
}

nlohmann::json to_json(const BackendAgreement& a) {
  return {{"tolerance_deg", a.tolerance_deg},   {"max_angle_ab_difference_deg", a.max_angle_ab_deg},
          {"max_angle_ac_difference_deg", a.max_angle_ac_deg}, {"angles_compared", a.angles},
          {"angles_within", a.within},          {"median_difference_deg", a.median_deg},
          {"worst_difference_deg", a.worst_deg}, {"worst_frame", a.worst_frame},
          {"unmatched_frames", a.unmatched_frames}};
}

}  // namespace sb
