// Which bend of the track's shape this frame's cloud covers best. ICP moves the last frame's
// shape rigidly: it follows the stick's move, not a change of its bend. When the stick springs
// back after the puck leaves (4 to 5 degrees a frame) the butt ends 30 to 45 mm off, the second
// pruning keeps the gloves there instead of the shaft, and the frame reads too little bend.
// Each candidate scales the shape's bend (about the straight template posed as the shape is)
// and is moved rigidly to where the cloud covers its shaft best; the one covering the most
// shaft vertices starts the frame. Coverage (the shape's vertices near the cloud), not ICP's fitness (the cloud's
// points near the shape): the player's points do not raise it. search_bend is the reference (a
// k-d tree of the cloud, a few thousand queries per candidate); GpuBendSearch does the same on
// the device, in ICP's submission (compute_shaders/bend_search.h).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/icp.h"
#include "runtime/pipeline.h"
#include "stick_template/stick_template.h"

namespace sb {

struct BendSearchOptions {
  // Scales of the shape's bend tried against the shape as it is (1), which a candidate must
  // cover better. Empty: no search. Down to 0.45, the largest one-frame change on synthetic
  // slap shots (7.3 to 3.3 degrees), up to 1.2 (loading: 1.5 deg a frame at 10 deg); steps
  // of 0.05, which the prune and bend passes refine.
  std::vector<double> scales = {0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.05, 1.1, 1.15, 1.2};
  // The coverage fit's reach per round (m), shrinking onto the last, within which a vertex
  // counts as covered: about the stereo noise.
  std::vector<double> reaches = {0.02, 0.015, 0.01, 0.007, 0.005};
};

struct BendSearchResult {
  std::vector<Vec3> shape;  // the chosen candidate, posed
  double scale = 1;         // its scale of the input shape's bend
  std::size_t covered = 0;  // its shaft vertices within the last reach of a cloud point
  double score = 0;         // CloudCoverage::Fit::score, what chose it
  std::size_t seen_vertices = 0;  // of the shaft vertices facing the cameras, which can be
  // Each candidate's score: the shape as it is, then the scales in order (0 for a scale of 1).
  std::vector<double> candidate_scores;
  // GPU only: coverage-fit rounds whose cross-covariance the polar iteration could not take
  // (near singular, or a reflection); such a round leaves the candidate's pose as it was where
  // the CPU reference takes the SVD's rotation. Never seen on a stick's cloud.
  std::size_t unsolved_rounds = 0;
  double wall_ms = 0;              // on the host (GPU: recording and choosing, not the wait)
  std::optional<double> gpu_ms;
};

// Those of `vertices` of `shape` (camera 0's frame, the camera at the origin) whose normals face
// the cameras: only that side can be covered by a cloud.
std::vector<std::int32_t> camera_facing(const StickTemplate& stick, const std::vector<Vec3>& shape,
                                        const std::vector<std::int32_t>& vertices);

// `shape`: the track's shape as ICP posed it on this frame; `cloud`: the frame's moving points;
// both in camera 0's frame (the camera at the origin).
BendSearchResult search_bend(const StickTemplate& stick, const std::vector<Vec3>& shape, const std::vector<Vec3>& cloud,
                             const BendSearchOptions& options = {});

// The straight template posed as `shape` is: the least-squares fit's shaft direction and
// centroid (as ICP posed the shape on the cloud), with the blade's roll about that direction.
// The whole stick's fit alone would roll a bent shape (the blade, off the axis, turns part of
// the bend into a roll: swing_rotations), and the bend the search scales would carry that roll.
RigidPose straight_pose_of(const StickTemplate& stick, const std::vector<Vec3>& shape);

// search_bend on the device. `shape` is the track's shape before ICP's pose, `pose` that pose:
// search_bend(stick, pose applied to shape, cloud, options), to rounding, the nearest cloud
// points of a hashed grid in double and the same rigid fits.
class GpuBendSearch final : public IcpFollower {
 public:
  GpuBendSearch(gpu::Context& context, const StickTemplate& stick, BendSearchOptions options = {});
  ~GpuBendSearch() override;

  // One submission of its own (the parity tests, compare).
  BendSearchResult run(const std::vector<Vec3>& shape, const RigidPose& pose, const std::vector<Vec3>& cloud);

  // Inside GpuIcp's submission (GpuIcp::run_followed): the frame's shape before ICP's pose, and
  // the cloud on the device, set before ICP runs; then result() for the pose ICP ended on.
  void follow(const std::vector<Vec3>& shape, DeviceCloud& cloud);
  void record_after_icp(gpu::Batch& batch, GpuSurface& shape, gpu::Buffer& state, std::uint32_t pose_offset) override;
  void ran(const gpu::BatchTimings& timings) override;
  BendSearchResult result(const RigidPose& pose);
  // After record_after_icp, into the same batch: the shape result() will give, dvec4 per vertex
  // (w 0) into `chosen`, for a stage that goes on from it on the device.
  void record_shape(gpu::Batch& batch, gpu::Buffer& chosen);
  // run()'s shape as record_shape made it on the device (the parity tests).
  const std::vector<Vec3>& device_shape() const { return device_shape_; }

 private:
  struct Buffers;
  gpu::Context& context_;
  const StickTemplate& stick_;
  BendSearchOptions options_;
  gpu::ComputePipeline grid_, search_, fit_, shape_kernel_;
  std::unique_ptr<Buffers> buffers_;
  // The frame followed: its shape, the straight template onto it, the candidates' fits as read back.
  const std::vector<Vec3>* shape_ = nullptr;
  DeviceCloud* cloud_ = nullptr;
  RigidPose straight_pose_;
  std::vector<double> fits_;
  // ICP's shape and pose on the device, as record_after_icp was given them.
  GpuSurface* shape_on_device_ = nullptr;
  gpu::Buffer* pose_on_device_ = nullptr;
  std::uint32_t pose_offset_ = 0;
  std::vector<Vec3> device_shape_;
  bool recorded_ = false, done_ = false;
  double host_ms_ = 0;
  std::optional<double> gpu_ms_;
};

}  // namespace sb
