// `stickbend eval`: a reconstruction against the truth of a synthetic shot.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace sb {

struct FrameEvaluation {
  int frame = 0;
  bool failed = false;  // no mesh, or a mesh that does not match the template
  std::string failure;
  double shaft_rms_mm = 0, shaft_max_mm = 0;
  double blade_rms_mm = 0, blade_max_mm = 0;
  double angle_ab_deg = 0, angle_ac_deg = 0;              // measured
  double truth_angle_ab_deg = 0, truth_angle_ac_deg = 0;  // from truth/angles.csv
  double angle_ab_error_deg = 0, angle_ac_error_deg = 0;  // measured - truth
  std::string quality;  // report.json's frames[].quality (ok, doubtful, failed); "unchecked" without one
};

struct ShotEvaluation {
  std::vector<FrameEvaluation> frames;
  // The frames evaluated, [first_frame, end_frame): the run's range (report.json), of an
  // interrupted run (complete false) up to the last frame it reached.
  int first_frame = 0, end_frame = 0;
  bool complete = true;
  int failed_frames = 0;
  int doubtful_frames = 0;  // frames the reconstruction itself flagged (report.json)
  // The largest |angle error| (A-B or A-C) over the frames rated ok and over those rated
  // doubtful: whether the ratings single out the wrong frames.
  double worst_ok_angle_error_deg = 0, worst_doubtful_angle_error_deg = 0;
  double mean_shaft_rms_mm = 0;  // over frames that did not fail
  double mean_blade_rms_mm = 0;
  double max_vertex_error_mm = 0;
  // The headline figure: error of the maximum bend angle over the shot (measured max - true max).
  double max_angle_ab_deg = 0, truth_max_angle_ab_deg = 0, max_angle_ab_error_deg = 0;
  double max_angle_ac_deg = 0, truth_max_angle_ac_deg = 0, max_angle_ac_error_deg = 0;
  // The frames reconstructed whose true A-C is under kStraightDeg, and the mean angles measured
  // on them: what a straight stick reads. An angle is a magnitude, so noise in the shape reads
  // as bend there; NaN where no such frame was reconstructed.
  static constexpr double kStraightDeg = 0.1;
  int straight_frames = 0;
  double straight_mean_angle_ab_deg = 0, straight_mean_angle_ac_deg = 0;
  // The frames reconstructed where the stick bends most (a true A-B of at least kBentShare of the
  // shot's true maximum, itself over kStraightDeg), and their mean signed angle errors: the
  // systematic part of the error there, which a shot's maximum mixes with one frame's noise. NaN
  // where no such frame was reconstructed.
  static constexpr double kBentShare = 0.5;
  int bent_frames = 0;
  double bent_mean_angle_ab_error_deg = 0, bent_mean_angle_ac_error_deg = 0;
};

// Compares OUT/meshes/NNNNNN.ply with SHOT/truth/meshes/NNNNNN.ply frame by frame, using the
// template in SHOT/truth/template for the shaft/blade split and the marker frames, and takes
// each frame's quality, the frames the run covered and the shot it was made from from
// OUT/report.json where it is there. Throws FileError when the truth is missing or malformed, or
// the result is of another shot; a missing or mismatched output mesh is a failed frame.
ShotEvaluation evaluate_reconstruction(const std::filesystem::path& out, const std::filesystem::path& shot);

nlohmann::json to_json(const ShotEvaluation& evaluation);

// Two reconstructions of one shot (the gpu backend's against the cpu's): how far apart their
// bend angles are, frame by frame and at the shot's maxima.
struct BackendAgreement {
  double tolerance_deg = 0.1;
  double max_angle_ab_deg = 0, max_angle_ac_deg = 0;  // |difference| of the shot's maxima
  std::size_t angles = 0, within = 0;  // per-frame angles (A-B and A-C) compared; at or under the tolerance
  double median_deg = 0, worst_deg = 0;
  int worst_frame = -1;  // the first with the largest difference; -1: none compared
  int unmatched_frames = 0;  // failed in one, not the other
};

// Frames are matched by number; frames failed in both are left out.
BackendAgreement compare_backends(const ShotEvaluation& reference, const ShotEvaluation& other, double tolerance_deg = 0.1);

nlohmann::json to_json(const BackendAgreement& agreement);

}  // namespace sb
