// Medial axis of the shaft points, robust to gloves and gaps. Each shaft point p, with the
// normal n of its closest template point and that point's depth h = n . offset above the
// template's own axis, says: the axis lies on the plane n . (p - c) = h (the "inward shift along
// the normal by the half-thickness", right for every face and edge of a 30 x 20 mm section).
// The points are cut into slices along the template axis and each slice's axis point is the
// least-squares point of its planes, outliers trimmed; where the visible faces leave a
// direction unseen (one flat face says nothing about where along it the axis is), a weak pull
// toward p - offset (the template's own answer) decides. Slices with too few points or too
// wide a spread of plane residuals (a glove, a stray blob) are dropped.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/curve_ransac.h"
#include "reconstruction/surface_correspondence.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

namespace gpu {
class Batch;
struct BatchTimings;
class Context;
}  // namespace gpu

// The shaft axis in the template frame (from TemplateLabels: butt_end, axis_direction,
// shaft_length).
struct ShaftAxis {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
  double length = 0;
};

struct MedialAxisOptions {
  double slice_length = 0.025;       // m along the axis
  std::size_t min_slice_points = 5;  // fewer: the slice is dropped
  double max_slice_spread = 0.004;   // median |plane residual| in the slice (m); above: dropped
  double prior_weight = 0.01;        // pull toward p - offset, relative to one plane
  double start_margin = 0.02;        // ignore the butt cap ...
  double end_margin = 0.05;          // ... and the hosel, where the shaft turns into the blade
  std::size_t min_slices = 6;        // fewer kept slices: the frame fails
};

struct MedialSlice {
  double s = 0;             // slice centre along the axis (m from the origin)
  Vec3 point = Vec3::Zero();  // the slice's median, camera frame
  std::size_t count = 0;
  double spread = 0;
  bool kept = false;
};

struct MedialAxisResult {
  bool ok = false;
  std::string failure;
  std::vector<double> s;       // kept slices: axial position (m) ...
  std::vector<Vec3> points;    // ... and medial point (camera frame)
  std::vector<MedialSlice> slices;  // all slices, kept or not
  std::size_t dropped_slices = 0;
  double wall_ms = 0;
};

// One shaft point as the slicing sees it (camera frame): its axial position s (m from the butt),
// the point, the unit normal of its surface point, the depth of that surface point above the
// axis along the normal, and p - offset (the axis point the template alone would give).
struct MedialSample {
  double s = 0;
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::Zero();
  double depth = 0;
  Vec3 prior = Vec3::Zero();
};

// The slicing on its own; non-finite samples are skipped. The tracker uses it with normals and
// offsets carried by the deformed shape of the previous frame.
MedialAxisResult slice_medial_axis(const std::vector<MedialSample>& samples, double shaft_length,
                                   const MedialAxisOptions& options = {});

// The slices' verdicts and the result, from each slice's fit (s, point, count, spread): both
// the CPU slicing and the GPU's end here.
MedialAxisResult keep_slices(std::vector<MedialSlice> slices, const MedialAxisOptions& options = {});

// Barycentric coordinates of q (on or near triangle abc) in it.
Vec3 barycentric(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

// The slicing's input for the kept cloud `points` on the shape `positions` (camera frame):
// each point's plane through the axis, from its surface point's normal (`surface`, one per
// point, on `triangles`) and the axial position and offset interpolated there from the
// vertices' (`axial_s`, the rest axis position; `offsets`, from the deformed axis). Offsets
// that follow the shape's bend make a bent shaft's planes meet on its bent axis.
std::vector<MedialSample> medial_samples(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                         const std::vector<Triangle>& triangles, const std::vector<Vec3>& positions,
                                         const std::vector<double>& axial_s, const std::vector<Vec3>& offsets);

// points: camera frame; surface: each point's closest template point (template frame, e.g.
// SurfacePruneResult::surface); pose: template -> camera.
MedialAxisResult compute_medial_axis(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                     const RigidPose& pose, const ShaftAxis& axis, const MedialAxisOptions& options = {});

// The second pruning and the medial axis as one stage: the cloud's points near a shape (the
// stick, not the gloves and arms that move with it), then the medial axis of those points.
//   CpuMedialAxis: SurfacePrune over CpuSurfaceCorrespondence, medial_samples, slice_medial_axis.
//   GpuMedialAxis: the correspondence and the slicing in one submission
//     (compute_shaders/medial_axis.h); only which points were kept and the slices come back.
struct MedialShape {
  std::vector<double> axial_s;  // per vertex: position along the rest shaft axis (m from the butt)
  double shaft_length = 0;
};

struct MedialStageResult {
  // The second pruning: ok/failure, the kept cloud (pixels where the input has them; normals,
  // the shape's, on the CPU only), `kept`. `surface` and `distances` on the CPU only: the GPU
  // keeps them on the device. wall_ms on the GPU: the whole submission.
  SurfacePruneResult prune;
  MedialAxisResult medial;  // run only where the pruning kept enough points
  std::optional<double> medial_gpu_ms;
  // The curve RANSAC's winner on the medial points, where the stage scored it too (GpuMedialAxis
  // with a GpuCurveRansac): CurveRansacStage::run then only refits.
  std::optional<CurveChoice> curve;
};

class MedialAxisStage {
 public:
  virtual ~MedialAxisStage() = default;
  // shape: posed, camera frame, the template's triangles; offsets: per vertex, from the
  // deformed axis (deformed_offsets).
  virtual void set_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) = 0;
  // cloud: camera frame; resident: its points on the device, which a GPU stage reads instead
  // of uploading them.
  virtual MedialStageResult run(const PointCloud& cloud, DeviceCloud* resident = nullptr) = 0;

 protected:
  // Throws std::invalid_argument where the shaft is shorter than the slicing's margins.
  MedialAxisStage(MedialShape shape, SurfacePruneOptions prune, MedialAxisOptions medial);
  // Throws std::invalid_argument where the shape or its offsets are not one per template vertex.
  void check_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) const;
  MedialShape shape_;
  SurfacePruneOptions prune_;
  MedialAxisOptions medial_;
};

class CpuMedialAxis final : public MedialAxisStage {
 public:
  CpuMedialAxis(MedialShape shape, SurfacePruneOptions prune = {}, MedialAxisOptions medial = {});
  void set_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) override;
  MedialStageResult run(const PointCloud& cloud, DeviceCloud* resident = nullptr) override;

 private:
  CpuSurfaceCorrespondence closest_;  // its model() is the shape
  std::vector<Vec3> offsets_;
};

// With `curve` (which must outlive it), the curve RANSAC's draw, scores and choice follow in
// the same submission, on the kept slices as the device has them; `curve`'s run() then refits.
class GpuMedialAxis final : public MedialAxisStage {
 public:
  GpuMedialAxis(gpu::Context& context, MedialShape shape, SurfacePruneOptions prune = {}, MedialAxisOptions medial = {},
                GpuCurveRansac* curve = nullptr);
  void set_shape(const TriangleMesh& shape, const std::vector<Vec3>& offsets) override;
  MedialStageResult run(const PointCloud& cloud, DeviceCloud* resident = nullptr) override;

  // The shape's topology only: its positions (shape_positions()) and offsets (shape_offsets(),
  // dvec4 per vertex: offset, axial s) are written on the device, by a stage recorded before
  // this one in the same submission (the bend step, then GpuShaftOffsets).
  void set_shape_on_device(const TriangleMesh& topology);
  gpu::Buffer& shape_positions();
  gpu::Buffer& shape_offsets();

  // run() recorded into a submission that another stage makes, and its result once that ran.
  struct Recorded {
    const PointCloud* cloud = nullptr;
    std::vector<std::uint32_t> kept_bits, curve_words;
    std::vector<double> slice_data;
    std::optional<MedialStageResult> finished;  // where nothing was recorded (an empty cloud)
    std::chrono::steady_clock::time_point start;
  };
  Recorded record(gpu::Batch& batch, const PointCloud& cloud, DeviceCloud* resident);
  MedialStageResult finish(Recorded& recorded, const gpu::BatchTimings& timings);

 private:
  gpu::Context& context_;
  GpuSurfaceCorrespondence closest_;
  gpu::ComputePipeline sample_, slice_, curve_input_;
  GpuCurveRansac* curve_;
  std::vector<double> offsets_;  // dvec4 per vertex: offset, axial s
  bool offsets_on_device_ = false;
  std::optional<gpu::Buffer> points_, offsets_buffer_, parameters_, samples_, slice_of_, counts_, members_,
      residuals_, slices_, kept_, curve_points_, curve_count_;
};

}  // namespace sb
