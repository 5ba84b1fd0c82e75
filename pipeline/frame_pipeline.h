// One frame of the reconstruction, stage by stage: stereo cloud, motion mask and pruning,
// global alignment (first frame, or after a lost track) or ICP from the previous frame's shape
// and a bend search, second pruning against that shape, medial axis, RANSAC curve, the FEM
// bend step and a final rigid alignment. The same sequence runs on either backend: `cpu` uses
// the CPU references, `gpu` the compute-shader stages (ICP with all its iterations and the
// final alignment, the second pruning with the medial axis's slicing and the curve's RANSAC;
// the bend solve where PipelineOptions::bend_solver gives the GPU solver; stereo and the motion
// mask where PipelineOptions::stereo_method gives SGM, gated there by the mask), each one
// submission, with the moving cloud kept on the device for ICP and the second prunings
// (DeviceCloud); the global alignment (Open3D), the bend search, the medial offsets
// (deformed_offsets) and the curve's refit are CPU on both, and so is the motion mask where
// stereo runs on the host, which needs it there.
#pragma once

#include <opencv2/core/mat.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "capture/stereo_calibration.h"
#include "fem_gpu/corotational.h"
#include "fem_gpu/corotational_gpu.h"
#include "fem_gpu/stick_constraints.h"
#include "geometry/types.h"
#include "pipeline/bend_search.h"
#include "pipeline/frame_quality.h"
#include "pipeline/shaft_curve.h"
#include "reconstruction/curve_ransac.h"
#include "reconstruction/global_alignment.h"
#include "reconstruction/icp.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/sgm.h"
#include "reconstruction/stereo.h"
#include "reconstruction/surface_correspondence.h"
#include "stick_template/stick_template.h"

namespace sb {

namespace gpu {
class Context;
}

enum class Backend { cpu, gpu };
const char* to_string(Backend backend);
Backend backend_from_string(const std::string& name);  // throws std::invalid_argument

// Which stereo matcher runs. automatic: SGM on the gpu backend on a device that is not a CPU
// (lavapipe runs it at about a second a frame against SGBM's tens of milliseconds), OpenCV SGBM
// otherwise; sgm on the cpu backend is the plain C++ reference.
enum class StereoMethod { automatic, sgbm, sgm };
StereoMethod stereo_method_from_string(const std::string& name);  // throws std::invalid_argument
// The bend step's solver: the CPU reference, the GPU solver, or automatic: the GPU solver on the
// gpu backend unless the device is a CPU (lavapipe, where it takes several times the CPU
// reference's time: fem_gpu/README.md), the CPU reference otherwise.
enum class BendSolverChoice { automatic, cpu, gpu };
BendSolverChoice bend_solver_from_string(const std::string& name);  // throws std::invalid_argument

struct PipelineOptions {
  StereoOptions stereo;
  StereoMethod stereo_method = StereoMethod::automatic;
  SgmOptions sgm;
  // Stereo matches only where the stick can be (stereo_region: the motion mask and the last
  // shape, the shape's depth band); off, the whole image over the whole depth range, as a
  // reference for the tests and the bench.
  bool restrict_stereo = true;
  StereoRegionOptions stereo_region;
  MotionMaskOptions motion;
  GlobalAlignmentOptions global;
  // A first pose under the global alignment's fitness bound, taken where the stick's own
  // vertices show it on the stick. At a shot's peak the moving cloud is mostly the player: the
  // true pose scored 0.22 to 0.29 there, wrong ones as much, but the right poses covered 0.54 to
  // 0.98 of their camera-facing blade and the wrong ones none (README, "Frame quality"). Such a
  // frame is rated doubtful.
  struct CoveredStart {
    bool enabled = true;
    double min_fitness = 0.2;
    double min_blade_covered = 0.8;   // of the blade's camera-facing vertices, within 5 mm of a point
    double min_shaft_covered = 0.25;  // of the shaft's
  } covered_start;
  // Frame to frame on the moving cloud, which holds the player too: the true pose leaves
  // 75 to 85% of it unmatched on a slap shot, so only a very low fitness means lost.
  IcpOptions icp{.min_fitness = 0.08};
  BendSearchOptions bend_search;  // after ICP, on frames that follow the track
  SurfacePruneOptions prune;
  MedialAxisOptions medial;
  CurveRansacOptions curve;
  fem::Material material;
  // fem's defaults (line 1e6 N/m a vertex): stiff enough that the constraint line follows the
  // curve, which goes on straight past its fitted range; a softer line lags it at the peak
  // (README, "How process follows the bend" and "Why the peak A-B angle read low", has the
  // weights tried).
  fem::StickConstraintWeights weights;
  fem::SolveOptions fem;         // CPU reference
  // Which solver the gpu backend's bend step runs (the cpu backend always runs the CPU
  // reference); report.json names the solver that ran.
  BendSolverChoice bend_solver = BendSolverChoice::automatic;
  fem::GpuSolveOptions gpu_fem;  // the GPU solver's, where it runs
  // The shaft curve's first fit takes the slices within curve_gate_m of RANSAC's quadratic, then
  // its robust refits weigh every slice (ShaftCurveOptions): README, "Why the peak A-B angle
  // read low".
  ShaftCurveOptions curve_fit;
  double curve_gate_m = 0.015;
  // Second pruning to FEM, repeated from the bent shape: one frame's change of bend (up to 6
  // degrees when the stick springs back) is more than one pass follows.
  int passes = 2;
  bool final_alignment = true;   // rigid ICP of the bent shape to the kept cloud
};

// The order stages run in; FrameResult::ms uses these names.
inline const std::vector<std::string> kStageNames = {"stereo", "motion_mask", "global_alignment", "icp", "bend_search",
                                                     "prune", "medial_axis", "curve", "fem", "final_alignment", "total"};

// What a frame asked of the device (FrameResult::gpu_counters), from gpu::GpuCounters: queue
// submissions, fence waits, dispatches, bytes up and down, GPU milliseconds from timestamps,
// and host_ms, the frame's wall time outside those waits and outside stereo where stereo runs
// on the host (the GPU SGM's host side counts). On the cpu backend everything but host_ms is 0.
inline const std::vector<std::string> kCounterNames = {"submissions", "waits",  "dispatches", "bytes_up",
                                                       "bytes_down",  "host_ms", "gpu_ms"};

struct FrameResult {
  bool ok = false;
  std::string failure;       // "<stage>: <why>" when the frame failed
  std::vector<Vec3> positions;  // every template vertex, deformed and posed, camera-0 frame
  PointCloud cloud;          // the points the shape was fitted to (after both prunings); normals on the cpu backend only
  ShaftCurve curve;          // the fitted shaft axis
  std::vector<double> tet_strain;  // equivalent strain per tet

  bool global_alignment = false;  // this frame (re)started the track
  std::size_t stereo_points = 0, moving_points = 0, kept_points = 0;
  cv::Rect stereo_rect;         // rectified left pixels stereo matched
  int stereo_min_disparity = 0, stereo_disparities = 0;  // the disparity window
  RigidPose motion;             // ICP's rigid move of the previous shape onto this frame
  double icp_fitness = 0, icp_rmse = 0;
  int icp_iterations = 0;
  double bend_scale = 1;          // the bend search's choice, of the track's bend
  std::size_t shaft_covered = 0;  // shaft vertices the cloud covers there (0: no search)
  std::size_t medial_slices = 0;
  std::uint32_t ransac_inliers = 0;
  double curve_rmse = 0;
  int fem_iterations = 0;       // outer iterations (CPU) or submissions (GPU)
  int fem_linear_iterations = 0;  // PCG iterations (GPU); 0 on the CPU
  double fem_residual = 0;
  bool fem_converged = false;
  // Passes whose GPU bend solve did not converge (a stall at its iteration cap: slap 41's frame
  // 22 at 10,000 iterations, relative residual 0.01) and were solved again by the CPU reference.
  int fem_cpu_fallbacks = 0;
  double final_fitness = 0;
  // What the frame's trust is judged on (pipeline/frame_quality.h); bend_rate_deg_s is the
  // caller's, which knows the frames before.
  FrameChecks checks;
  std::map<std::string, double> ms;      // wall time per stage (kStageNames)
  std::map<std::string, double> gpu_ms;  // GPU time per stage, where timestamps exist
  std::map<std::string, double> gpu_counters;  // kCounterNames
};

// What the next frame starts from: the last good frame's shape, and its rigid move, where ICP
// starts (a blade at 30 m/s moves 11 cm a frame, more than ICP's reach from a standing start).
struct Track {
  // Lost frames in a row after which the next frame aligns from scratch: by then the stick has
  // moved too far from the last good shape for ICP to find it (a released cantilever shot: 291
  // mm RMS after 6 lost frames, and a track that came back rolled 171 degrees).
  static constexpr int kRealignAfterLostFrames = 3;

  std::vector<Vec3> shape;  // the last good frame's positions; empty: align from scratch
  RigidPose motion;         // the last frame's ICP move; identity after a lost frame
  int lost_in_a_row = 0;

  void good(std::vector<Vec3> positions, const RigidPose& frame_motion);
  void advance(const FrameResult& r);  // good(...) or lost(), from the frame's result
  // A failed or skipped frame: the next restarts from the last good shape, at rest, or from
  // scratch after kRealignAfterLostFrames of them.
  void lost();
};

class FramePipeline {
 public:
  // `context` is required for Backend::gpu and unused for cpu. Throws std::invalid_argument
  // for a template or calibration the stages cannot use.
  FramePipeline(const StickTemplate& stick, const StereoCalibration& calibration, Backend backend,
                gpu::Context* context, PipelineOptions options = {});
  ~FramePipeline();

  // left/right: the frame's images; neighbour_left: camera 0 one frame before (or after, for
  // the first frame) for the motion mask.
  FrameResult run(const cv::Mat& left, const cv::Mat& right, const cv::Mat& neighbour_left, const Track& track);

  Backend backend() const { return backend_; }
  std::string bend_solver_name() const;
  std::string stereo_name() const;  // StereoStage::name of the matcher that runs

 private:
  struct Stages;
  // FrameResult::checks of a good frame, from its final shape and curve (the bend step's own
  // ones are set as it runs).
  void measure_checks(FrameResult& r, const Track& track) const;
  const StickTemplate& stick_;
  const StereoCalibration& calibration_;
  Backend backend_;
  gpu::Context* context_;  // null on the cpu backend
  PipelineOptions options_;
  std::unique_ptr<Stages> stages_;
};

}  // namespace sb
