// Rigid point-to-plane ICP of the template surface to a cloud that covers only the visible side
// of the stick. Correspondences go from cloud points to the template surface (the nearest
// vertices, then their one-rings; see surface_correspondence.h), with Tukey weights on the point-to-surface
// distance; the 6x6 normal equations are summed over points and solved in double. CpuIcp is the
// reference; GpuIcp runs every iteration on the device in one submission (compute_shaders/icp.h):
// the same algorithm in double, its sums in another fixed order, so the two agree to rounding
// wherever their searches pick the same triangles.
#pragma once

#include <Eigen/Core>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/surface_correspondence.h"

namespace sb {

class DeviceCloud;

namespace gpu {
class Batch;
class Buffer;
struct BatchTimings;
}  // namespace gpu

struct IcpOptions {
  int max_iterations = 30;
  double max_distance = 0.02;            // Tukey cut-off and inlier distance (m)
  double translation_tolerance = 1e-5;   // stop when an update moves less (m)
  double rotation_tolerance = 1e-5;      // ... and turns less (rad)
  std::size_t min_points = 100;          // fewer (finite) cloud points: fail
  double min_fitness = 0.3;              // inlier share at the end below this: fail
};

// One iteration's sums.
struct IcpSums {
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
  double weight = 0, inliers = 0, inlier_squared = 0;
};

struct IcpResult {
  bool ok = false;
  std::string failure;
  RigidPose pose;              // template -> camera; the initial pose when the frame failed
  double fitness = 0;          // share of cloud points within max_distance of the surface
  double rmse = 0;             // of those inliers' distances (m)
  std::size_t inliers = 0;
  std::size_t points = 0;      // finite cloud points used
  int iterations = 0;
  bool converged = false;
  double wall_ms = 0;
  std::optional<double> gpu_ms;  // its dispatches (not an IcpFollower's)
};

class IcpStage {
 public:
  explicit IcpStage(IcpOptions options) : options_(options) {}
  virtual ~IcpStage() = default;
  virtual void set_surface(const TriangleMesh& surface) = 0;
  // cloud: camera frame (non-finite points are left out); initial: template -> camera (the
  // previous frame's pose). resident: the same points on the device, which a GPU stage reads
  // instead of uploading them (where it holds no non-finite point); the CPU ignores it.
  virtual IcpResult run(const std::vector<Vec3>& cloud, const RigidPose& initial, DeviceCloud* resident = nullptr) = 0;
  const IcpOptions& options() const { return options_; }

 private:
  IcpOptions options_;
};

class CpuIcp final : public IcpStage {
 public:
  explicit CpuIcp(IcpOptions options = {}) : IcpStage(options) {}
  void set_surface(const TriangleMesh& surface) override { closest_.set_surface(surface); }
  IcpResult run(const std::vector<Vec3>& cloud, const RigidPose& initial, DeviceCloud* resident = nullptr) override;

 private:
  // Per cloud point, where it was last searched (template frame), and its nearest template
  // vertices found there, or (beyond) how far it was then at least from every triangle. ICP
  // moves the points less and less: while the candidates found there still vouch for a point's
  // nearest vertices (CpuSurfaceCorrespondence::NearestVertices) the k-d tree is not asked
  // again; while it stays beyond the cut-off by more than its move, it needs no search at all
  // (most of a moving cloud is the player, far from the stick). And while its rings are the
  // same and the triangle they chose stays nearer than the others could have come, only that
  // triangle is asked. None of these changes a sum.
  struct Searched {
    Vec3 at = Vec3::Zero();
    CpuSurfaceCorrespondence::NearestVertices nearest;  // before the first search: none
    double beyond = 0;
    CpuSurfaceCorrespondence::LastChoice chosen;  // before the first search: none
  };
  IcpSums accumulate(const std::vector<Vec3>& cloud, const RigidPose& pose, const Vec3& centre,
                     std::vector<Searched>& searched);
  CpuSurfaceCorrespondence closest_;
};

// A GPU stage that goes on from the pose ICP ends on, recorded into GpuIcp's submission after
// its iterations, so that the pose need not come back to the host in between.
class IcpFollower {
 public:
  virtual ~IcpFollower() = default;
  // `shape`: the surface ICP moved, before its pose; `state`: the pose as POSE_DOUBLES
  // (compute_shaders/surface_search.h) from double `pose_offset` on.
  virtual void record_after_icp(gpu::Batch& batch, GpuSurface& shape, gpu::Buffer& state, std::uint32_t pose_offset) = 0;
  // Once the submission ran: its dispatches' timings (the follower's by its own labels).
  virtual void ran(const gpu::BatchTimings& timings) = 0;
};

class GpuIcp final : public IcpStage {
 public:
  explicit GpuIcp(gpu::Context& context, IcpOptions options = {});
  void set_surface(const TriangleMesh& surface) override { surface_.set(surface); }
  IcpResult run(const std::vector<Vec3>& cloud, const RigidPose& initial, DeviceCloud* resident = nullptr) override;
  // run(), with `follower` recorded after the iterations in the same submission (also where
  // ICP fails: the follower's result is then for a pose the caller does not use).
  IcpResult run_followed(const std::vector<Vec3>& cloud, const RigidPose& initial, DeviceCloud* resident,
                         IcpFollower* follower);

  // ICP recorded into a submission that another stage makes (record), and its result once that
  // submission ran (finish): run_followed() is the two around a batch of its own.
  struct Recorded {
    IcpResult result;           // final already where nothing was recorded (the input failed)
    bool recorded = false;
    std::vector<double> state;  // ICP_STATE_DOUBLES, filled when the batch ran
    RigidPose initial;
    std::chrono::steady_clock::time_point start;  // wall_ms counts from here
  };
  Recorded record(gpu::Batch& batch, const std::vector<Vec3>& cloud, const RigidPose& initial, DeviceCloud* resident,
                  IcpFollower* follower = nullptr);
  IcpResult finish(Recorded& recorded, const gpu::BatchTimings& timings, IcpFollower* follower = nullptr);
  // The surface ICP matches against (set_surface's), e.g. for positions another stage writes on
  // the device (GpuSurface::set_topology).
  GpuSurface& surface() { return surface_; }

 private:
  gpu::Context& context_;
  gpu::ComputePipeline terms_, update_;
  GpuSurface surface_;
  std::optional<gpu::Buffer> points_, state_, partials_;
};

}  // namespace sb
