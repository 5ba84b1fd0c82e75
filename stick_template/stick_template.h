// The template bundle every later stage loads: the remeshed surface, its tets (on exactly the
// surface's vertices) and the labels. Built from any closed stick surface, saved and loaded
// as a directory.
#pragma once

#include "geometry/files.h"
#include "geometry/types.h"
#include "stick_template/labels.h"
#include "stick_template/remesh.h"
#include "stick_template/tetgen.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace sb {

struct StickTemplate {
  TriangleMesh surface;
  TetMesh volume;  // volume.vertices == surface.vertices
  TemplateLabels labels;
};

struct TemplateOptions {
  RemeshOptions remesh;
  TetgenOptions tetgen;
  LabelOptions labels;
  // A stick's longest extent must lie in this range (m); outside it, units are likely wrong.
  double min_length = 0.3;
  double max_length = 5.0;
  // Called with one line after each step (counts and time), for progress output.
  std::function<void(const std::string&)> progress;
  // Called with each warning (what was mended in the input) when it arises, before the slow
  // steps; TemplateBuildReport::warnings keeps them too.
  std::function<void(const std::string&)> warning;
};

struct TemplateBuildReport {
  int input_vertices = 0;
  int input_triangles = 0;
  bool flipped_input = false;  // the input faced inward and was turned outward
  double remesh_edge_length = 0;
  int remesh_rounds = 0;
  double remesh_seconds = 0;
  double tetgen_seconds = 0;
  int attempts = 0;  // remesh + tetgen runs (another jitter seed when TetGen added vertices)
  double label_seconds = 0;
  std::vector<std::string> warnings;  // prepare_stick_surface's
};

struct TemplateBuild {
  StickTemplate stick;
  TemplateBuildReport report;
};

// Checks and mends the input (prepare_stick_surface: closed, then oriented outward and freed
// of stray parts, with warnings; then a plausible size), remeshes it, rounds the coordinates
// to float (so every file format holds them exactly), tetrahedralizes and labels.
// Throws TemplateError with a clear message for bad input or a failed step.
TemplateBuild build_template(const TriangleMesh& input, const TemplateOptions& options = {});

struct TemplateCheck {
  bool ok = true;
  std::vector<std::string> problems;
  std::string summary() const;  // the problems, "; " between them
};

// Tet vertices equal the surface vertices, every tet has positive volume, every vertex is
// used by a tet, the tets' boundary is the surface, and the labels index valid vertices.
TemplateCheck check_template(const StickTemplate& stick);

// Writes DIR atomically: surface.ply, volume.node + volume.ele (TetGen format, 0-based),
// labels.json and the manifest template.json. A failed save leaves no DIR behind. An existing DIR
// that is no template is refused unless `force` (geometry/files.h: ProductKind).
void save_template(const std::filesystem::path& dir, const StickTemplate& stick, bool force = false);
// The template bundle as a kind of output directory, for commands that check --out up front.
const ProductKind& template_product();

// Throws FileError naming the file that is missing or malformed, or the problems of a bundle
// that fails check_template.
StickTemplate load_template(const std::filesystem::path& dir);

inline constexpr const char* kTemplateFormat = "stickbend-template";
inline constexpr int kTemplateVersion = 1;

}  // namespace sb
