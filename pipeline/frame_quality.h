// How far a frame that did not fail can be trusted. A frame can pass every stage and still be
// wrong: a pose end for end, a bend the track has not caught up with yet (a shot that starts
// bent), a curve fitted to a short piece of the shaft. The pipeline measures FrameChecks on
// every good frame; assess_frame judges them against FrameQualityOptions. A doubtful frame
// keeps its shape and angles, with its reasons beside them (report.json, angles.csv, eval),
// so that it is never reported as plainly good.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "pipeline/shaft_curve.h"
#include "stick_template/stick_template.h"

namespace sb {

enum class FrameQuality { ok, doubtful, failed };
const char* to_string(FrameQuality quality);

struct FrameChecks {
  double curve_coverage = 0;       // the shaft curve's fitted range over the shaft's length
  double curve_length_ratio = 1;   // the curve's arc length over the shaft, over the shaft's length
  double line_residual_mm = 0;     // RMS of the constraint line from its targets after the last bend step
  double last_pass_change_mm = 0;  // the most a shaft vertex moved in the last prune-to-FEM pass
  double blade_drop_mm = 0;        // the blade's centre below the butt end, along camera 0's image rows
  double pose_jump_mm = 0;         // tracked frames: shaft RMS from the last frame's motion carried on
  // Per third of the shaft (butt, middle, hosel): of its vertices facing the camera, the share
  // with a kept cloud point within 5 mm of the final shape.
  std::array<double, 3> shaft_thirds_covered{};
  // Of the blade's vertices facing the camera, the share with a kept cloud point within 5 mm
  // (1 where none faces it: nothing to judge).
  double blade_covered = 1;
  double bend_rate_deg_s = 0;      // the larger of |change of A-B| and |of A-C| since the last good frame, per second
  // Where the track started on the stick's coverage under the global alignment's fitness bound
  // (PipelineOptions::covered_start): that fitness; 0 elsewhere.
  double covered_start_fitness = 0;
};

// The bounds. Each is set from the six clean 60-frame shots of the README's table (their worst
// frame, with a margin) and checked on seeds no test or bound used (README, "Frame quality").
struct FrameQualityOptions {
  double min_curve_coverage = 0.6;
  double max_curve_stretch = 0.03;  // |length ratio - 1|: the shaft does not stretch
  double max_line_residual_mm = 4.5;
  double max_last_pass_change_mm = 25;
  // The blade below the hands: cameras are upright (image rows level), so in camera 0's frame
  // (y down) a stick whose blade sits above its butt end is upside down.
  double min_blade_drop_mm = 0;
  double max_pose_jump_mm = 40;
  // A slap shot's stick springs back at up to 2,000 deg/s (7.3 degrees a frame at 275 fps, the
  // synthetic shots' truth); a track that turns faster has lost the bend.
  double max_bend_rate_deg_s = 3000;
  // A third of the shaft that the kept cloud barely touches is not where the stick is: when
  // the stick springs back the shape's butt end is left off the cloud (a wrong frame's third
  // 0.09 to 0.23 covered, right ones 0.38 and more).
  double min_shaft_third_covered = 0.3;
  // A shaft posed on something else straight (the player's arm, on a rig from above: the
  // thirds 0.62 to 0.65 covered there) leaves its blade in the air: none of it covered on
  // those frames; on right ones 0.18 and more on the six shots, 0.058 at the fastest frame of
  // the rig from above (README, "Frame quality").
  double min_blade_covered = 0.02;
};

struct FrameAssessment {
  FrameQuality quality = FrameQuality::failed;  // until a frame is assessed
  std::vector<std::string> reasons;  // doubtful: each check that did not pass, with its value and bound
};

FrameAssessment assess_frame(const FrameChecks& checks, const FrameQualityOptions& options);

// The measurements the checks need, from the frame's own data.
double curve_length_ratio(const ShaftCurve& curve, double shaft_length);
double blade_drop_mm(const StickTemplate& stick, const std::vector<Vec3>& positions);

}  // namespace sb
