// Reading what the viewer shows: a `stickbend process` result directory (docs/output-format.md)
// or, until one exists, a synthetic shot's truth/ directory, which has the same meshes/ layout.
// Vulkan-free and window-free, so tests and `render` use it alike.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "viewer/scene.h"

namespace sb::viewer {

// Bad or incomplete input (no meshes, a frame with another vertex count, an unreadable CSV).
// The message names the file and says what to do.
class ResultError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AngleSample {
  int frame = 0;
  double angle_ab_deg = 0;
  double angle_ac_deg = 0;
};

// What a result directory holds, as found on disk when it was scanned.
struct ResultIndex {
  std::filesystem::path dir;               // the directory holding meshes/
  std::vector<int> frames;                 // frame numbers with a mesh, ascending
  std::vector<std::filesystem::path> mesh_paths;  // one per frame
  std::optional<std::filesystem::path> rest_path;  // template/surface.ply when present
  std::vector<AngleSample> angles;          // angles.csv rows; empty when absent
  std::optional<std::filesystem::path> shot_dir;  // the shot, when `dir` is SHOT/truth
};

// Accepts OUT, SHOT/truth or SHOT (then SHOT/truth). Throws ResultError when there is no
// meshes/ folder or no NNNNNN.ply in it. `allow_empty` (for --follow, while process has not
// finished its first frame) accepts an empty meshes/ folder.
ResultIndex scan_result(const std::filesystem::path& dir, bool allow_empty = false);

// The mesh of the i-th indexed frame, checked against `reference` (same vertex count and
// triangles); throws ResultError naming the file otherwise.
TriangleMesh load_frame(const ResultIndex& index, std::size_t i, const TriangleMesh* reference);

// The rest shape: template/surface.ply when it matches frame meshes, else the first frame.
TriangleMesh load_rest(const ResultIndex& index);

// The largest |angle| of both angles and the frame it is at; nullopt without angles.
struct AngleMaximum {
  int frame_ab = 0;
  double angle_ab_deg = 0;
  int frame_ac = 0;
  double angle_ac_deg = 0;
};
std::optional<AngleMaximum> angle_maximum(const std::vector<AngleSample>& angles);

}  // namespace sb::viewer

namespace sb::viewer {

// One frame ready to draw: its mesh, each vertex's deflection from rest (meters), the rest
// shape fitted onto it at the grip (the ghost), and its point cloud when OUT/clouds has one.
struct LoadedFrame {
  int frame = 0;
  TriangleMesh mesh;
  std::vector<double> deflection;
  double max_deflection = 0;
  std::vector<Vec3> rest_fitted;
  std::optional<PointCloud> cloud;
  std::string cloud_error;  // a cloud file that could not be read; the mesh is still shown
};
LoadedFrame load_deflected_frame(const ResultIndex& index, std::size_t i, const TriangleMesh& rest);

// What to draw of a frame: the mesh coloured on the scale 0 .. max_deflection, and the overlays asked for.
DrawScene make_scene(const LoadedFrame& frame, double max_deflection, bool ghost, bool cloud);

}  // namespace sb::viewer

namespace sb::viewer {

// A result as the window keeps it: every frame loaded once, by frame number (process may finish
// frames out of order), the colour scale and bounds over all of them, and what went wrong.
struct ResultCache {
  ResultIndex index;
  std::optional<TriangleMesh> rest;
  std::map<int, LoadedFrame> frames;
  std::map<int, std::string> frame_errors;  // frames that could not be loaded, and why
  double max_deflection = 0;                // meters, over the loaded frames
  Bounds bounds;                            // over the loaded frames
  std::string error;                        // about the result as a whole; empty: fine

  // The frame at a position of index.frames; nullptr when it failed to load.
  const LoadedFrame* at(std::size_t position) const;
  // Why the frame at `position` failed; empty when it did not.
  std::string error_at(std::size_t position) const;
};

// Re-scans `dir` and loads the frames not loaded before. Never throws for bad input: problems
// land in `error` (no meshes yet, unreadable angles.csv) or `frame_errors` (one bad frame).
void refresh(const std::filesystem::path& dir, ResultCache& cache);

}  // namespace sb::viewer
