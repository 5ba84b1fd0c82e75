// Rigid point-to-plane ICP of the template surface to a cloud that covers only the visible side
// of the stick. Correspondences go from cloud points to the template surface (nearest vertex,
// then its one-ring; see surface.h), with Tukey weights on the point-to-surface distance; the
// 6x6 normal equations are summed over points in double, in point order, and solved in double.
// CpuIcp and GpuIcp share the loop and the sums and differ only in how the correspondences are
// found: the GPU's search picks each point's triangle, the point on it is finished in double,
// so the two follow the same iterates wherever they pick the same triangles. (The sums on the
// GPU in float, by a fixed-order reduction, parted the two backends' poses by 0.05 mm, and the
// frames' thresholds downstream turned that into bend angles up to degrees apart.)
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/surface.h"

namespace sb {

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
  std::optional<double> gpu_ms;  // all dispatches
};

class IcpStage {
 public:
  explicit IcpStage(IcpOptions options) : options_(options) {}
  virtual ~IcpStage() = default;
  virtual void set_surface(const TriangleMesh& surface) = 0;
  // cloud: camera frame; initial: template -> camera (the previous frame's pose).
  IcpResult run(const std::vector<Vec3>& cloud, const RigidPose& initial);
  const IcpOptions& options() const { return options_; }

 protected:
  virtual void begin(const std::vector<Vec3>& cloud) = 0;
  // Each cloud point's closest surface point (template frame) at `pose`; `cloud` is the one
  // begin() was given.
  virtual void correspond(const std::vector<Vec3>& cloud, const RigidPose& pose, std::vector<SurfacePoint>& out,
                          double& gpu_ms) = 0;

 private:
  IcpSums accumulate(const std::vector<Vec3>& cloud, const RigidPose& pose, const Vec3& centre, double& gpu_ms);
  IcpOptions options_;
  std::vector<SurfacePoint> correspondences_;
};

class CpuIcp final : public IcpStage {
 public:
  explicit CpuIcp(IcpOptions options = {}) : IcpStage(options) {}
  void set_surface(const TriangleMesh& surface) override { closest_.set_surface(surface); }

 protected:
  void begin(const std::vector<Vec3>&) override {}
  void correspond(const std::vector<Vec3>& cloud, const RigidPose& pose, std::vector<SurfacePoint>& out,
                  double&) override {
    out = closest_.run(cloud, pose).closest;
  }

 private:
  CpuSurfaceCorrespondence closest_;
};

class GpuIcp final : public IcpStage {
 public:
  explicit GpuIcp(gpu::Context& context, IcpOptions options = {}, std::uint32_t workgroup_size = 64);
  void set_surface(const TriangleMesh& surface) override;

 protected:
  void begin(const std::vector<Vec3>& cloud) override { correspondence_.upload_points(cloud); }
  void correspond(const std::vector<Vec3>&, const RigidPose& pose, std::vector<SurfacePoint>& out,
                  double& gpu_ms) override {
    correspondence_.correspond_uploaded(pose, out, gpu_ms);  // the cloud begin() uploaded
  }

 private:
  GpuSurfaceCorrespondence correspondence_;
};

}  // namespace sb
