// Tetrahedralization by the `tetgen` program (Debian ships TetGen as a program, not a
// library): the surface goes out as .smesh, the tets come back from .node/.ele.
#pragma once

#include "geometry/types.h"
#include "stick_template/template_error.h"

#include <filesystem>
#include <string>

namespace sb {

// TetGen needed Steiner points: the surface is too coarse for its shape, or unlucky.
class SteinerPointsError : public TemplateError {
 public:
  using TemplateError::TemplateError;
};

// The tetgen program found at configure time (CMake's TETGEN_EXECUTABLE).
std::filesystem::path default_tetgen_executable();

struct TetgenOptions {
  std::filesystem::path executable = default_tetgen_executable();
  // -p: the input is a surface (PLC); -Y: no Steiner points on it; -Q: quiet; -z: 0-based
  // output; -O2/1: optimize by flips only (the default scheme also inserts vertices). No -q:
  // quality refinement would add vertices.
  std::string switches = "pYQzO2/1";
  // When that leaves slivers the FEM rejects (tet_shape_ratio at most kFlatTetRatio; 3 of
  // 29,235 tets at 10k vertices), TetGen runs again with more flipping (optimization level 9).
  std::string sliver_switches = "pYQzO9/1";
};

struct TetgenResult {
  TetMesh mesh;
  int flipped_tets = 0;  // listed with negative orientation by TetGen and reordered here
  bool retried = false;  // the first run left slivers; this is the sliver_switches run
  double seconds = 0;
};

// Tetrahedralizes the solid bounded by a closed surface without adding vertices: the result's
// vertices are exactly the surface's, and every tet is above the FEM's flatness limit
// (kFlatTetRatio). Throws TemplateError for an open surface, a TetGen failure (with TetGen's own
// message) or flat tets after the retry, and
// SteinerPointsError if TetGen added vertices.
TetgenResult tetrahedralize(const TriangleMesh& surface, const TetgenOptions& options = {});

}  // namespace sb
