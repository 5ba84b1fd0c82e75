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
  std::vector<FittedCurve> curves;          // curves.csv rows; empty when absent
  std::optional<std::filesystem::path> tets_path;  // template/volume.ele, for strain/NNNNNN.csv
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

// template/volume.ele when present (empty otherwise); throws ResultError for a damaged one.
std::vector<Tet> load_tets(const ResultIndex& index);

// strain/NNNNNN.csv (`tet,strain`, one row per tet, in tet order); throws ResultError naming the
// file for a missing header, a bad row or another row count than `tet_count`.
std::vector<double> read_tet_strain(const std::filesystem::path& path, std::size_t tet_count);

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
  std::vector<double> strain;  // per vertex (the max of its tets); empty without strain/NNNNNN.csv
  double max_strain = 0;
  std::string strain_error;    // a strain file that could not be read
  std::optional<FittedCurve> curve;  // this frame's row of curves.csv
};
// `tets` (load_tets) turns strain/NNNNNN.csv into per-vertex strain; empty: no strain.
LoadedFrame load_deflected_frame(const ResultIndex& index, std::size_t i, const TriangleMesh& rest,
                                 const std::vector<Tet>& tets = {});

enum class ColourBy { deflection, strain };
ColourBy parse_colour(const std::string& name);  // throws std::invalid_argument

struct SceneOptions {
  ColourBy colour = ColourBy::deflection;
  double max_deflection = 0;  // meters: the top of the deflection scale
  double max_strain = 0;      // the top of the strain scale
  bool ghost = false;
  bool cloud = false;
  bool curve = false;
};

// What to draw of a frame: the mesh coloured on the chosen scale (grey when strain is asked for
// and the frame has none), and the overlays asked for where the frame has them.
DrawScene make_scene(const LoadedFrame& frame, const SceneOptions& options);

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
  double max_strain = 0;                    // over the loaded frames
  std::vector<Tet> tets;                    // template/volume.ele; empty: no strain shown
  std::string tets_error;                   // why volume.ele could not be read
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
