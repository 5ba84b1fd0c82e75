// First-frame global alignment of the template to the pruned cloud: Open3D FPFH features and
// RANSAC (4 correspondences a hypothesis, 40,000 iterations, edge-length and distance
// checkers), then our ICP. The stick is nearly symmetric about its shaft axis, so the pose
// turned 180 degrees about that axis is refined too and the better ICP fitness kept; below a
// fitness threshold the frame fails with that reason. FPFH features along a plain shaft all look
// alike, so candidate poses laid along the straightest long run of cloud points (the shaft) are
// refined too and compete on fitness. Open3D stays inside the .cpp.
#pragma once

#include <string>

#include "geometry/types.h"
#include "reconstruction/icp.h"
#include "reconstruction/medial_axis.h"

namespace sb {

struct GlobalAlignmentOptions {
  double voxel_size = 0.010;           // downsampling for features (m); DESIGN: 5 mm fragile, 10 mm works
  double normal_radius_factor = 2.0;   // normals: radius = factor * voxel
  double feature_radius_factor = 5.0;  // FPFH radius (a larger one flips the stick end for end)
  int ransac_n = 4;
  // On the stick, whose shaft FPFH features all look alike, 4-point hypotheses often pass no
  // check at all in 40,000 iterations (measured: 0 validations at 10 mm voxels, even on an
  // ideal sampled cloud); then RANSAC is rerun with this many (0: never).
  int fallback_ransac_n = 3;
  bool mutual_filter = false;
  int ransac_iterations = 40000;
  double ransac_confidence = 0.999;
  double ransac_distance_factor = 1.5;  // max correspondence distance = factor * voxel
  double edge_length_similarity = 0.9;
  int template_samples = 20000;        // uniform samples of the template surface
  bool try_flipped = true;
  // Besides FPFH's: poses from the straightest long run of cloud points (the shaft), scored, the
  // best few refined by ICP: FPFH alone finds a wrong pose, or none, on most frames of a slap
  // shot (README, "How process follows the bend").
  bool shaft_line_candidates = true;
  double shaft_line_distance = 0.015;  // inlier distance from the line (m)
  int shaft_line_iterations = 2000;
  int shaft_line_roll_steps = 24;      // about the shaft axis (15 degrees)
  // Candidates refined by ICP from each of the 4 placements along the line (2 directions, the
  // butt at either end of the run): seed 31 of the slap shot, with the 6 best of all refined,
  // got 6 rolls of the end-for-end pose (fitness 0.338, 0.85 m off) and none of the right one.
  int shaft_line_refined = 2;
  // Every candidate pose (FPFH's, its flip, the shaft line's) is ranked by an ICP on every
  // coarse_point_stride-th cloud point for at most coarse_iterations; the refined_in_full best
  // are then refined on the whole cloud from their candidate poses, and the best of those kept.
  int coarse_point_stride = 4;
  int coarse_iterations = 10;
  int refined_in_full = 2;
  // ICP fitness below this: the frame fails. The moving cloud holds the player too: on a
  // synthetic slap shot the true pose scores 0.34 to 0.59, wrong ones below 0.25.
  double min_fitness = 0.3;
  std::size_t min_points = 200;        // fewer cloud points: fail before any work
  int seed = 1;                        // Open3D's global random seed
  IcpOptions icp{.max_iterations = 40, .max_distance = 0.015};
};

struct GlobalAlignmentResult {
  bool ok = false;
  std::string failure;
  RigidPose pose;                      // template -> camera
  RigidPose ransac_pose;               // before ICP
  double ransac_fitness = 0;           // Open3D's, on the downsampled clouds
  std::size_t ransac_correspondences = 0;
  int ransac_n_used = 0;               // 4, or the fallback
  double fitness = 0, rmse = 0;        // of the kept ICP
  // `pose` is ICP's refinement of the best candidate, also where the fitness bound refused it
  // (then `ok` is false): a caller that knows the stick can judge that pose by other means.
  bool refined = false;
  std::string method;                  // "fpfh" or "shaft line": where the kept pose came from
  bool flipped = false;                // the 180-degree turn of the FPFH pose won
  double fitness_direct = 0, fitness_flipped = 0;  // theirs in the coarse ranking
  double features_ms = 0, ransac_ms = 0, icp_ms = 0, wall_ms = 0;
};

GlobalAlignmentResult align_global(const TriangleMesh& template_surface, const ShaftAxis& axis, const PointCloud& cloud,
                                   const GlobalAlignmentOptions& options = {});

// The pose turned 180 degrees about the template's shaft axis (applied in the template frame).
RigidPose flipped_about_axis(const RigidPose& pose, const ShaftAxis& axis);

}  // namespace sb
