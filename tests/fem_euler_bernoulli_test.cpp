// Cantilever with a small tip load against Euler-Bernoulli, w = F L^3 / (3 E I).
// Linear tets are too stiff in bending (shear locking) until the mesh is fine both along the
// beam and through its thickness; the coarse case records by how much at DESIGN's resolution.
#include "fem_gpu/box_mesh.h"
#include "fem_gpu/corotational.h"
#include "fem_test_helpers.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace sb::fem {
namespace {

using test::near;
using test::vertices_where;

// Tip deflection of the FEM cantilever over Euler-Bernoulli's, for a tip load that EB says
// deflects the tip by 1/400 of the length (small, so the geometry stays linear).
double deflection_ratio(const Vec3& size, const std::array<int, 3>& cells) {
  const TetMesh mesh = make_box_tet_mesh(size, cells);
  const Material material;
  const double inertia = size.y() * size.z() * size.z() * size.z() / 12.0;  // bending across z
  const double length = size.x();
  const double expected = length / 400.0;
  const double load = 3.0 * material.youngs_modulus * inertia * expected / (length * length * length);

  const auto root = vertices_where(mesh, [](const Vec3& p) { return near(p.x(), 0.0); });
  const auto tip = vertices_where(mesh, [&](const Vec3& p) { return near(p.x(), length); });
  std::vector<NodalForce> forces;
  for (std::int32_t v : tip) forces.push_back({v, Vec3(0.0, 0.0, load / static_cast<double>(tip.size()))});

  CorotationalSolver solver(mesh, material);
  const SolveResult result = solver.solve(test::clamp(mesh, root, 1e12), {}, {}, forces);
  EXPECT_TRUE(result.converged) << result.message;
  double deflection = 0.0;
  for (std::int32_t v : tip) deflection += result.positions[v].z() - mesh.vertices[v].z();
  deflection /= static_cast<double>(tip.size());
  const double ratio = deflection / expected;
  std::printf("  %.2f m x %.0f x %.0f mm at %dx%dx%d cells (%zu vertices, %zu tets): "
              "tip deflection %.4f of Euler-Bernoulli, %d outer iterations, %.0f ms\n",
              length, 1e3 * size.y(), 1e3 * size.z(), cells[0], cells[1], cells[2], mesh.vertices.size(),
              mesh.tets.size(), ratio, result.outer_iterations, result.milliseconds);
  return ratio;
}

TEST(FemEulerBernoulli, RefinedSlenderCantileverWithinFivePercent) {
  // L/h = 20 keeps it slender (shear adds 0.2% to the deflection); 16 cells through the bending
  // thickness and 1.7 mm along the beam bring the locking under 5%.
  const double ratio = deflection_ratio(Vec3(0.4, 0.030, 0.020), {240, 3, 16});
  EXPECT_NEAR(ratio, 1.0, 0.05);
}

TEST(FemEulerBernoulli, CoarseDesignBeamIsAboutTwiceTooStiff) {
  // DESIGN measured 0.52 at this resolution; the position-constrained fit mostly shifts weights.
  const double ratio = deflection_ratio(Vec3(1.5, 0.030, 0.020), {183, 3, 2});
  EXPECT_GT(ratio, 0.45);
  EXPECT_LT(ratio, 0.60);
}

}  // namespace
}  // namespace sb::fem
