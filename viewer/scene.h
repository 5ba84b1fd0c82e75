// What the renderer draws, as plain data: a mesh with per-vertex normals and colours, and a
// camera. Vulkan-free, so a test can project vertices with exactly the renderer's camera.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "pipeline/shaft_curve.h"

namespace sb::viewer {

// Interleaved as the vertex shader reads it (viewer/shaders/mesh_vert.vert).
struct DrawVertex {
  std::array<float, 3> position;  // meters, camera-0 frame
  std::array<float, 3> normal;
  std::array<float, 3> colour;    // linear RGB in [0, 1]
};

struct DrawMesh {
  std::vector<DrawVertex> vertices;
  std::vector<std::uint32_t> indices;  // three per triangle, two per line, one per point
};

// Everything one image shows: the shaded mesh and the optional overlays. Overlay vertices have a
// zero normal, which the fragment shader draws unlit.
struct DrawScene {
  DrawMesh mesh;    // triangles
  DrawMesh ghost;   // lines: the rest shape's edges, fitted onto the frame at the grip
  DrawMesh points;  // points: the frame's point cloud
  DrawMesh curve;   // lines: the fitted shaft axis (curves.csv)
};

// One row of curves.csv: the fitted shaft axis (pipeline/shaft_curve.h; meters, camera-0 frame).
struct FittedCurve {
  int frame = 0;
  ShaftCurve axis;
};

// Blue (0) -> cyan -> green -> yellow -> red (1); t is clamped to [0, 1].
std::array<float, 3> colour_map(double t);

// The vertices of the grip: the `fraction` of the stick's length at the end away from the
// blade, found from the geometry alone (principal axis; the blade end is the wider one).
std::vector<std::int32_t> grip_vertices(const TriangleMesh& rest, double fraction = 0.25);

// Distance of each vertex of `mesh` from the rest shape after the rigid fit (Kabsch) of the rest
// shape's `anchor` vertices onto the same vertices of `mesh` (all vertices when empty). With the
// grip as anchor, a stick that swings without bending stays at zero and a bent one reads as
// the blade's displacement relative to the hands. Same vertex count required (load_frame checks).
std::vector<double> deflection_from_rest(const TriangleMesh& mesh, const TriangleMesh& rest,
                                         const std::vector<std::int32_t>& anchor = {});
// The rest shape's vertices moved by that rigid fit (what deflection is measured from).
std::vector<Vec3> rest_fitted_to(const TriangleMesh& mesh, const TriangleMesh& rest,
                                 const std::vector<std::int32_t>& anchor = {});

// The unique edges of `triangles` over `positions`, as a line list in one colour.
DrawMesh make_ghost_lines(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles);
// One point per cloud point, in one colour.
DrawMesh make_cloud_points(const PointCloud& cloud);

// The curve sampled at `samples` points evenly in s, as a line list in one colour.
DrawMesh make_curve_lines(const FittedCurve& curve, int samples = 64);

// Smooth normals, colours from `values` / `max_value` through colour_map (deflection or strain
// per vertex). Empty `values`: one neutral grey (a frame without strain when strain is asked for).
DrawMesh make_draw_mesh(const TriangleMesh& mesh, const std::vector<double>& values, double max_value);

// Per-vertex strain from per-tet strain: the largest of the tets sharing the vertex, so that a
// peak inside the section still shows on the surface. Tets with out-of-range vertices are skipped.
std::vector<double> strain_per_vertex(const std::vector<Tet>& tets, const std::vector<double>& tet_strain,
                                      std::size_t vertex_count);

enum class ViewPreset { front, side, orbit };
ViewPreset parse_view(const std::string& name);  // throws std::invalid_argument

struct Camera {
  Eigen::Vector3d eye{0, 0, -1};
  Eigen::Vector3d target{0, 0, 0};
  Eigen::Vector3d up{0, -1, 0};  // the camera-0 frame has y down
  double fov_y_deg = 35;
  double near_m = 0.05;
  double far_m = 50;
};

struct Bounds {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(1e30);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-1e30);
  void add(const TriangleMesh& mesh);
  bool empty() const { return (min.array() > max.array()).any(); }
};

// A camera that frames `bounds` whole (within 90% of the view) at `aspect` (width / height).
// front looks along camera 0's axis, side from its right, orbit from `orbit_deg` around the
// vertical, 20 deg above.
Camera frame_camera(const Bounds& bounds, ViewPreset view, double aspect, double orbit_deg = 45);

// The orbit camera of the window: yaw/pitch about target, a distance; pan moves the target.
Camera orbit_camera(const Eigen::Vector3d& target, double distance, double yaw_deg, double pitch_deg);

// World -> Vulkan clip space (x right, y down, depth 0 at near to 1 at far).
Eigen::Matrix4d view_projection(const Camera& camera, double aspect);

// Where a world point lands in a width x height image (continuous pixel coordinates, pixel
// (i, j) covers [i, i+1) x [j, j+1)); z is the clip w (> 0 in front of the camera).
Eigen::Vector3d project_to_pixel(const Eigen::Matrix4d& view_projection, const Vec3& p, int width, int height);

}  // namespace sb::viewer
