// The co-rotational solver against CalculiX (C3D4, *STATIC with NLGEOM) on the same mesh: a
// cantilever clamped at x = 0 whose tip is pushed 0.25 m sideways (about 20 degrees of rotation
// at the tip, so a linear solve is visibly off).
#include "fem_gpu/box_mesh.h"
#include "fem_gpu/calculix.h"
#include "fem_gpu/corotational.h"
#include "fem_test_helpers.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace sb::fem {
namespace {

using test::near;
using test::vertices_where;

// max over vertices |u - reference| / max over vertices |reference|
double relative_difference(const std::vector<Vec3>& u, const std::vector<Vec3>& reference) {
  double difference = 0.0, largest = 0.0;
  for (std::size_t v = 0; v < u.size(); ++v) {
    difference = std::max(difference, (u[v] - reference[v]).norm());
    largest = std::max(largest, reference[v].norm());
  }
  return difference / largest;
}

TEST(FemCalculix, NonlinearCantileverMatchesWithinThreePercent) {
  ASSERT_TRUE(calculix_available()) << "ccx (CalculiX) is not on PATH; install calculix-ccx";
  const double length = 1.0, tip_push = 0.25;
  const TetMesh mesh = make_box_tet_mesh(Vec3(length, 0.030, 0.020), {40, 3, 2});
  const Material material;
  const auto root = vertices_where(mesh, [](const Vec3& p) { return near(p.x(), 0.0); });
  const auto tip = vertices_where(mesh, [&](const Vec3& p) { return near(p.x(), length); });

  std::vector<PrescribedDisplacement> prescribed;
  for (std::int32_t v : root) {
    for (int axis = 0; axis < 3; ++axis) prescribed.push_back({v, axis, 0.0});
  }
  for (std::int32_t v : tip) prescribed.push_back({v, 2, tip_push});
  const auto work_dir = std::filesystem::path(STICKBEND_TEST_TMP) / "fem_calculix_cantilever";
  const std::vector<Vec3> reference = run_calculix_static(mesh, material, prescribed, {}, work_dir);

  // The same boundary conditions as stiff penalties: the clamp in all directions, the tip in z only.
  constexpr double kStiff = 1e12;  // N/m, 1e4 times the largest element stiffness entry
  auto constraints = test::clamp(mesh, root, kStiff);
  for (std::int32_t v : tip) {
    constraints.push_back({v, mesh.vertices[v] + Vec3(0.0, 0.0, tip_push), kStiff, Vec3::UnitZ()});
  }
  CorotationalSolver solver(mesh, material);
  const SolveResult result = solver.solve(constraints);
  ASSERT_TRUE(result.converged) << result.message;
  SolveOptions linear_only;
  linear_only.max_outer_iterations = 1;  // R = I: plain linear elasticity
  const SolveResult linear = solver.solve(constraints, {}, linear_only);

  auto displacements = [&](const SolveResult& r) {
    std::vector<Vec3> u(mesh.vertices.size());
    for (std::size_t v = 0; v < u.size(); ++v) u[v] = r.positions[v] - mesh.vertices[v];
    return u;
  };
  const double corotational_difference = relative_difference(displacements(result), reference);
  const double linear_difference = relative_difference(displacements(linear), reference);
  std::printf("  %zu vertices, %zu tets, tip pushed %.2f m: co-rotational vs CalculiX NLGEOM %.3f%% of the "
              "max displacement (%d outer iterations, %.0f ms); linear vs CalculiX %.2f%%\n",
              mesh.vertices.size(), mesh.tets.size(), tip_push, 100.0 * corotational_difference,
              result.outer_iterations, result.milliseconds, 100.0 * linear_difference);
  EXPECT_LT(corotational_difference, 0.03);
  EXPECT_GT(linear_difference, 0.03);  // the case really is geometrically nonlinear
}

}  // namespace
}  // namespace sb::fem
