// Closest points on the template surface, and the second pruning that keeps cloud points near
// the aligned template (removing gloves and arms that move with the stick).
//
//   CpuSurfaceCorrespondence / GpuSurfaceCorrespondence: the CORRESPONDENCE_NEAREST nearest
//     template vertices, then the closest point on their one-rings of triangles (the ICP
//     correspondence; in double on the CPU; on the GPU the search in float and the point on
//     the triangle in double, compute_shaders/surface_search.glsl). The CPU asks Embree first
//     whether anything lies within the caller's reach, and leaves the points that are farther
//     (most of a moving cloud is the player) without a search.
//   EmbreeClosestPoint: the exact closest point on the whole surface (rtcPointQuery), an
//     independent reference.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <span>
#include <vector>

#include "compute_shaders/surface_search.h"
#include "geometry/types.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

namespace gpu {
class Batch;
}
class DeviceCloud;

// A triangle mesh with its vertex-to-triangle adjacency (CSR).
struct SurfaceModel {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
  std::vector<Vec3> normals;                  // per triangle, unit
  // Per triangle a ball around it (centroid, radius): a point farther from the ball than the
  // best distance so far needs no closest point on that triangle, which costs more.
  std::vector<Eigen::Vector4d> balls;
  std::vector<std::uint32_t> ring_offsets;    // vertices.size() + 1
  std::vector<std::uint32_t> ring_triangles;  // triangles around vertex v: [offsets[v], offsets[v+1])
  // No point of the surface is farther than this from a vertex (its longest edge), so a point
  // whose nearest vertex is d away lies at least d - longest_edge from the surface.
  double longest_edge = 0;
  static SurfaceModel from_mesh(const TriangleMesh& mesh);
};

// Closest point on triangle abc to p (Ericson's region test).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

struct SurfacePoint {
  Vec3 point = Vec3::Zero();   // on the surface, template frame
  Vec3 normal = Vec3::Zero();  // of its triangle, unit, template frame
  double distance = 0.0;       // from the (template-frame) cloud point
  std::int32_t triangle = -1;
};

// The closest point to p (template frame) on triangle t of m, with the triangle's normal and
// the distance, in double. Where that point lies on an edge or a vertex of t, the triangles
// around t's vertices are tried too and the nearest wins, ties to the smallest index: points
// on an edge are as near to both its triangles, and which one a search saw first (or float
// rounding) would otherwise decide the normal. Both correspondence stages finish with this,
// the GPU on the triangle its float search picked, so their outputs are the same wherever the
// two searches pick a triangle of the same neighbourhood.
SurfacePoint point_on_triangle(const SurfaceModel& m, std::int32_t t, const Vec3& p);

// Which of the rings' triangles a search chose (before point_on_triangle), and how near any
// other one of them came to the point (a lower bound; infinity with no other). Distances change
// no more than the point moves, so while the chosen triangle stays nearer than `others` less
// the move, the same rings would choose it again.
struct RingChoice {
  std::int32_t triangle = -1;
  double others = 0;
};

// The closest point to p on the triangles around the given vertices (their one-rings, in this
// order, ties to the first seen), finished by point_on_triangle. Indices of 0xffffffff end the
// list. The search both correspondence stages run (the GPU's in float, the host's in double).
// `choice`, where given, gets the triangle chosen and the bound on the others.
SurfacePoint closest_on_rings(const SurfaceModel& m, std::span<const std::uint32_t> vertices, const Vec3& p,
                              RingChoice* choice = nullptr);

// Embree's tree over a SurfaceModel's triangles (float boxes, double distances), refitted
// where a new shape keeps the triangles. The model must outlive it, unmoved, until the next set().
class EmbreeTriangles {
 public:
  EmbreeTriangles();
  ~EmbreeTriangles();
  void set(const SurfaceModel& model);
  // The exact closest point to p within `within` (m), ties (1e-12 m) to the smallest triangle
  // index whatever order the tree is visited in; none that near: triangle -1, distance `within`.
  SurfacePoint closest(const Vec3& p, double within) const;
  // Whether some triangle comes within `within` of p (stops at the first found).
  bool any_within(const Vec3& p, double within) const;

 private:
  SurfacePoint query(const Vec3& p, double within, bool any) const;
  struct Scene;
  std::unique_ptr<Scene> scene_;
};

struct CorrespondenceResult {
  std::vector<SurfacePoint> closest;  // one per cloud point
  double wall_ms = 0.0;
  std::optional<double> gpu_ms;
};

// points: camera frame; pose: template -> camera. Correspondences are in the template frame.
class SurfaceCorrespondenceStage {
 public:
  virtual ~SurfaceCorrespondenceStage() = default;
  virtual void set_surface(const TriangleMesh& surface) = 0;
  // resident: the same points on the device, which a GPU stage reads instead of uploading them;
  // the CPU stages ignore it. within (m): how near the caller needs the answers; the CPU stages
  // give a point with nothing that near triangle -1 and distance `within` (a lower bound of its
  // distance), and the GPU answers every point.
  virtual CorrespondenceResult run(const std::vector<Vec3>& points, const RigidPose& pose,
                                   DeviceCloud* resident = nullptr,
                                   double within = std::numeric_limits<double>::infinity()) = 0;
};

class CpuSurfaceCorrespondence final : public SurfaceCorrespondenceStage {
 public:
  CpuSurfaceCorrespondence();
  ~CpuSurfaceCorrespondence() override;
  void set_surface(const TriangleMesh& surface) override;
  CorrespondenceResult run(const std::vector<Vec3>& points, const RigidPose& pose, DeviceCloud* resident = nullptr,
                           double within = std::numeric_limits<double>::infinity()) override;
  // The template vertices nearest to where a search was made, nearest first, of which the
  // first CORRESPONDENCE_NEAREST gave the rings, and how near the next vertex was. Distances to
  // a vertex change no more than the point moves, so while the CORRESPONDENCE_NEAREST-th nearest
  // candidate from where the point is now stays nearer than `outside` less the move, its
  // nearest vertices are among the candidates. Default-made (outside 0) it promises nothing.
  static constexpr std::size_t kNearestCandidates = 12;
  struct NearestVertices {
    std::array<std::uint32_t, kNearestCandidates> candidates{};  // 0xffffffff past the mesh's vertices
    // To the first: the point is at least this less SurfaceModel::longest_edge off the surface.
    double nearest = 0;
    double outside = 0;  // to the nearest vertex that is not a candidate (infinity: none)
  };
  // A point's last ring search: its rings (the nearest vertices, in index order), where it was
  // made, and the triangle chosen. Default-made it promises nothing.
  struct LastChoice {
    std::array<std::uint32_t, CORRESPONDENCE_NEAREST> rings{};
    Vec3 at = Vec3::Zero();
    RingChoice choice;
  };
  // One point, template frame (used by the CPU ICP); `found`, where given, gets its nearest
  // vertices, `last` the search's choice.
  SurfacePoint closest(const Vec3& template_point, NearestVertices* found = nullptr, LastChoice* last = nullptr) const;
  // The same search with the nearest vertices taken from an earlier one's candidates, made
  // `moved` (m) from here; none where the candidates no longer vouch for them (then search
  // anew). Where those are `last`'s rings and `last`'s triangle is still nearer than its
  // others less the point's move since, only that triangle is asked (the rings would choose it
  // again); otherwise `last` gets this search's choice.
  std::optional<SurfacePoint> closest_from(const Vec3& template_point, double moved, const NearestVertices& found,
                                           LastChoice* last = nullptr) const;
  // Whether some triangle comes within `within` of the point (template frame).
  bool any_within(const Vec3& template_point, double within) const { return triangles_.any_within(template_point, within); }
  const SurfaceModel& model() const { return model_; }

 private:
  struct Tree;
  SurfaceModel model_;
  std::unique_ptr<Tree> tree_;
  EmbreeTriangles triangles_;
};

class EmbreeClosestPoint final : public SurfaceCorrespondenceStage {
 public:
  EmbreeClosestPoint();
  ~EmbreeClosestPoint() override;
  void set_surface(const TriangleMesh& surface) override;
  CorrespondenceResult run(const std::vector<Vec3>& points, const RigidPose& pose, DeviceCloud* resident = nullptr,
                           double within = std::numeric_limits<double>::infinity()) override;

 private:
  SurfaceModel model_;
  EmbreeTriangles triangles_;
};

// A surface on the device for the GPU correspondence and ICP kernels: its topology (triangles
// and one-rings) uploaded when it changes, once per template; its positions (dvec4) uploaded
// with the next batch that uses them. Needs the device's shaderFloat64.
class GpuSurface {
 public:
  explicit GpuSurface(gpu::Context& context);
  void set(const TriangleMesh& surface);
  // set()'s topology only: the positions are written into vertices() on the device by another
  // stage (dvec4 per vertex) before this surface is read there.
  void set_topology(const TriangleMesh& surface);
  // Adds the positions of the last set() to `batch`, where they changed since the last upload.
  void upload_positions(gpu::Batch& batch);
  std::size_t vertex_count() const { return vertex_count_; }
  gpu::Buffer& vertices() { return *vertices_; }
  gpu::Buffer& triangles() { return *triangles_; }
  gpu::Buffer& ring_offsets() { return *ring_offsets_; }
  gpu::Buffer& ring_triangles() { return *ring_triangles_; }

 private:
  gpu::Context& context_;
  std::vector<Triangle> topology_;  // of the uploaded rings, to see a new template
  std::vector<double> positions_;   // dvec4 per vertex
  bool positions_pending_ = false;
  std::size_t vertex_count_ = 0;
  std::optional<gpu::Buffer> vertices_, triangles_, ring_offsets_, ring_triangles_;
};

// The whole search on the device, one submission a call: the cloud and the surface's positions
// up, each point's closest surface point (64 bytes) down.
class GpuSurfaceCorrespondence final : public SurfaceCorrespondenceStage {
 public:
  explicit GpuSurfaceCorrespondence(gpu::Context& context, std::uint32_t workgroup_size = 64);
  void set_surface(const TriangleMesh& surface) override { surface_.set(surface); }
  CorrespondenceResult run(const std::vector<Vec3>& points, const RigidPose& pose, DeviceCloud* resident = nullptr,
                           double within = std::numeric_limits<double>::infinity()) override;
  // The search recorded into `batch` (the points and the surface's positions up, if needed):
  // the buffers of the points and of the answers (2 dvec4 a point,
  // compute_shaders/surface_correspondence.h), for a stage that goes on from them on the device.
  struct Recorded {
    gpu::Buffer& points;   // dvec4 a point, as the search read them
    gpu::Buffer& closest;
  };
  Recorded record(gpu::Batch& batch, const std::vector<Vec3>& points, const RigidPose& pose, DeviceCloud* resident);
  const GpuSurface& surface() const { return surface_; }
  GpuSurface& surface() { return surface_; }

 private:
  gpu::Context& context_;
  gpu::ComputePipeline pipeline_;
  GpuSurface surface_;
  std::optional<gpu::Buffer> points_, pose_, closest_;
};

struct SurfacePruneOptions {
  double max_distance = 0.010;    // keep points within this of the aligned template (m)
  std::size_t min_points = 100;   // fewer kept and the frame fails
};

struct SurfacePruneResult {
  bool ok = false;
  std::string failure;
  PointCloud cloud;                      // kept points; normals: template normals in camera frame
  std::vector<std::uint32_t> kept;       // indices into the input
  std::vector<SurfacePoint> surface;     // the kept points' closest template points (template frame)
  std::vector<float> distances;          // per input point (m); past max_distance maybe a lower bound
  double wall_ms = 0.0;
  std::optional<double> gpu_ms;
};

// Why an empty cloud, or too few kept points of it, fail the frame; empty where `kept` is enough.
std::string prune_failure(std::size_t points, std::size_t kept, const SurfacePruneOptions& options);

// Second pruning over any correspondence stage: CpuSurfaceCorrespondence (the cpu backend's),
// the GPU shader, or EmbreeClosestPoint (the tests' exact reference).
class SurfacePrune {
 public:
  SurfacePrune(SurfaceCorrespondenceStage& closest, SurfacePruneOptions options = {})
      : closest_(closest), options_(options) {}
  // cloud: camera frame; pose: template -> camera (the aligned template).
  // resident: the cloud's points on the device, for a GPU correspondence stage.
  SurfacePruneResult run(const PointCloud& cloud, const RigidPose& pose, DeviceCloud* resident = nullptr);

 private:
  SurfaceCorrespondenceStage& closest_;
  SurfacePruneOptions options_;
};

}  // namespace sb
