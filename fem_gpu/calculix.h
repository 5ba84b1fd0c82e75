// CalculiX (ccx) as an independent reference solver for the same tet mesh: writes a C3D4 deck,
// runs ccx in a work directory and reads the nodal displacements back from its .dat file.
// For tests and benchmarks only; the pipeline never calls an external solver.
#pragma once

#include "fem_gpu/corotational.h"

#include <filesystem>
#include <span>
#include <vector>

namespace sb::fem {

// One prescribed displacement component: vertex, axis (0 = x, 1 = y, 2 = z), value (m).
struct PrescribedDisplacement {
  std::int32_t vertex = 0;
  int axis = 0;
  double value = 0.0;
};

struct CalculixOptions {
  bool nonlinear_geometry = true;  // *STEP, NLGEOM
  int increments = 10;             // fixed increment size 1 / increments over the step
};

// True when `ccx` is on PATH.
bool calculix_available();

// Static analysis with C3D4 elements; returns one displacement per vertex. Throws
// std::runtime_error with the end of ccx's output when ccx fails or its output cannot be read.
std::vector<Vec3> run_calculix_static(const TetMesh& mesh, const Material& material,
                                      std::span<const PrescribedDisplacement> prescribed,
                                      const CalculixOptions& options,
                                      const std::filesystem::path& work_dir);

}  // namespace sb::fem
