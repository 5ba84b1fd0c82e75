// The CPU co-rotational solver: input checks, rotation extraction, invariance, convergence,
// warm starts, the stick constraint builder, and timing on DESIGN's 2,208-vertex beam.
#include "fem_gpu/box_mesh.h"
#include "fem_gpu/corotational.h"
#include "fem_gpu/stick_constraints.h"
#include "fem_test_helpers.h"
#include "geometry/stats.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace sb::fem {
namespace {

using test::ArcBend;
using test::near;
using test::vertices_where;

const Vec3 kBeam(1.5, 0.030, 0.020);  // DESIGN's beam; it bends across the 20 mm (z) side

bool mentions(const std::vector<std::string>& problems, const std::string& what) {
  for (const auto& p : problems) {
    if (p.find(what) != std::string::npos) return true;
  }
  return false;
}

// DESIGN's frame: the line on the +y side face at mid-height pulled onto the bent axis plus
// the half-width offset; the blade stand-in (the last 0.1 m of the -y face) held against roll.
std::vector<PositionConstraint> stick_frame(const TetMesh& mesh, const ArcBend& bend) {
  StickTargets targets;
  targets.line_offset = Vec3(0.0, kBeam.y() / 2, 0.0);
  targets.line_vertices = vertices_where(mesh, [](const Vec3& p) {
    return near(p.y(), kBeam.y() / 2) && near(p.z(), 0.0) && p.x() <= 1.35;
  });
  for (std::int32_t v : targets.line_vertices) targets.line_curve_points.push_back(bend.axis_point(mesh.vertices[v]));
  targets.blade_vertices = vertices_where(mesh, [](const Vec3& p) { return near(p.y(), -kBeam.y() / 2) && p.x() >= 1.4; });
  for (std::int32_t v : targets.blade_vertices) targets.blade_targets.push_back(bend(mesh.vertices[v]));
  return make_stick_constraints(targets);
}

TEST(FemBoxMesh, MatchesDesignBeamAndIsPositivelyOriented) {
  const TetMesh mesh = make_box_tet_mesh(kBeam, {183, 3, 2});
  EXPECT_EQ(mesh.vertices.size(), 2208u);
  EXPECT_EQ(mesh.tets.size(), 6588u);
  double volume = 0.0;
  for (const Tet& t : mesh.tets) {
    const double v = tet_volume(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], mesh.vertices[t[3]]);
    ASSERT_GT(v, 0.0);
    volume += v;
  }
  EXPECT_NEAR(volume, kBeam.prod(), 1e-12);
  EXPECT_TRUE(validate(mesh).empty());
}

TEST(FemValidate, ReportsInvertedFlatAndUnused) {
  TetMesh mesh = make_box_tet_mesh(Vec3(0.1, 0.03, 0.02), {4, 2, 2});
  std::swap(mesh.tets[3][1], mesh.tets[3][2]);  // inverted
  const Tet flat = mesh.tets[7];
  mesh.vertices.push_back(0.5 * (mesh.vertices[flat[0]] + mesh.vertices[flat[1]]));  // on an edge
  mesh.tets.push_back({flat[0], flat[1], flat[2], static_cast<std::int32_t>(mesh.vertices.size() - 1)});
  mesh.vertices.emplace_back(1.0, 1.0, 1.0);  // in no tet

  const auto problems = validate(mesh);
  for (const auto& p : problems) std::printf("  validate: %s\n", p.c_str());
  EXPECT_TRUE(mentions(problems, "inverted tets (negative volume): 1 (3)"));
  EXPECT_TRUE(mentions(problems, "degenerate (flat) tets: 1 ("));
  EXPECT_TRUE(mentions(problems, "vertices in no tet: 1 ("));
  EXPECT_THROW(CorotationalSolver(mesh, Material{}), FemError);
}

TEST(FemValidate, ReportsConstraintsThatLeaveRigidMotionsFree) {
  const TetMesh mesh = make_box_tet_mesh(kBeam, {30, 3, 2});
  CorotationalSolver solver(mesh, Material{});
  const auto two = test::clamp(mesh, {0, 1}, 1e6);
  EXPECT_TRUE(mentions(validate(mesh, two), "leave 1 of 6 rigid motions"));  // roll about the pair
  EXPECT_THROW(solver.solve(two), FemError);
  EXPECT_TRUE(mentions(validate(mesh, {}), "leave 6 of 6 rigid motions"));

  // A straight constraint line alone leaves the roll about it free, whatever its length.
  const auto line = test::clamp(
      mesh, vertices_where(mesh, [](const Vec3& p) { return near(p.y(), kBeam.y() / 2) && near(p.z(), 0.0); }), 1e5);
  EXPECT_TRUE(mentions(validate(mesh, line), "leave 1 of 6 rigid motions"));
  try {
    solver.solve(line);
    ADD_FAILURE() << "a singular system was solved";
  } catch (const FemError& e) {
    std::printf("  solve: %s\n", e.what());
  }

  // One vertex off the line (a blade constraint) pins the roll, however low its weight.
  auto held = line;
  held.push_back({static_cast<std::int32_t>(mesh.vertices.size() - 1), mesh.vertices.back(), 1.0, Vec3::Zero()});
  EXPECT_TRUE(validate(mesh, held).empty());
  EXPECT_TRUE(solver.solve(held).converged);

  // Single-axis constraints count per direction: z on three vertices leaves x, y and the roll free.
  std::vector<PositionConstraint> z_only;
  for (std::int32_t v : {0, 3, static_cast<int>(mesh.vertices.size() - 1)}) {
    z_only.push_back({v, mesh.vertices[v], 1e6, Vec3::UnitZ()});
  }
  EXPECT_TRUE(mentions(validate(mesh, z_only), "leave 3 of 6 rigid motions"));
}

TEST(FemValidate, ReportsBadConstraintValues) {
  const TetMesh mesh = make_box_tet_mesh(Vec3(0.1, 0.03, 0.02), {2, 1, 1});
  auto constraints = test::clamp(mesh, {0, 1, 2, 3}, 1e6);
  constraints[0].vertex = 1000;
  constraints[1].weight = -1.0;
  constraints[2].target.x() = NAN;
  const std::vector<NodalForce> forces = {{-1, Vec3::UnitZ()}};
  const auto problems = validate(mesh, constraints, forces);
  EXPECT_TRUE(mentions(problems, "constraints with a vertex index out of range: 1 (0)"));
  EXPECT_TRUE(mentions(problems, "weight is not positive and finite: 1 (1)"));
  EXPECT_TRUE(mentions(problems, "non-finite target: 1 (2)"));
  EXPECT_TRUE(mentions(problems, "forces with a vertex index out of range"));

  CorotationalSolver solver(mesh, Material{});
  const std::vector<Vec3> too_short(3, Vec3::Zero());
  EXPECT_THROW(solver.solve(test::clamp(mesh, {0, 1, 2, 3}, 1e6), too_short), FemError);
}

TEST(FemSolver, RigidRotationOfTheTargetsGivesNoStrain) {
  const TetMesh mesh = make_box_tet_mesh(Vec3(0.3, 0.03, 0.02), {10, 3, 2});
  CorotationalSolver solver(mesh, Material{});
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 shift(0.1, -0.2, 0.3);
  std::vector<PositionConstraint> constraints;
  for (std::int32_t v : vertices_where(mesh, [](const Vec3& p) { return near(p.x(), 0.0); })) {
    constraints.push_back({v, q * mesh.vertices[v] + shift, 1e8, Vec3::Zero()});
  }
  SolveOptions options;
  options.tolerance_m = 1e-10;
  const SolveResult result = solver.solve(constraints, {}, options);
  ASSERT_TRUE(result.converged) << result.message;
  const CorotationalSolver::Energy energy = solver.energy(result.positions, constraints);
  std::printf("  rigid 40 deg rotation from rest: %d outer iterations, elastic energy %.3g J\n",
              result.outer_iterations, energy.elastic);
  double error = 0.0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    error = std::max(error, (result.positions[v] - (q * mesh.vertices[v] + shift)).norm());
  }
  EXPECT_LT(error, 1e-9);
  EXPECT_LT(energy.elastic, 1e-12);
  EXPECT_LT(std::abs(energy.total), 1e-12);
}

TEST(FemSolver, BendsTheDesignBeamOntoTheCurveAndWarmStartsFaster) {
  const TetMesh mesh = make_box_tet_mesh(kBeam, {183, 3, 2});
  CorotationalSolver solver(mesh, Material{});
  const ArcBend bend{kBeam.x(), 25.0 * M_PI / 180.0};
  const auto constraints = stick_frame(mesh, bend);

  const SolveResult cold = solver.solve(constraints);
  ASSERT_TRUE(cold.converged) << cold.message;
  EXPECT_LT(cold.last_update_m, 1e-6);
  // The arc needs end moments, which only the line can apply (through its last vertices, off
  // the shear centre, so the shaft also twists a little): the line lands on the curve in the
  // middle and is pulled off it by millimetres near its ends.
  double line_error = 0.0, middle_error = 0.0;
  for (const PositionConstraint& c : constraints) {
    const double error = (cold.positions[c.vertex] - c.target).norm();
    line_error = std::max(line_error, error);
    const double x = mesh.vertices[c.vertex].x();
    if (x > 0.4 && x < 1.0) middle_error = std::max(middle_error, error);
  }
  EXPECT_LT(line_error, 1e-2);
  EXPECT_LT(middle_error, 1e-3);

  SolveOptions plain;
  plain.anderson_depth = 0;
  const SolveResult unaccelerated = solver.solve(constraints, {}, plain);
  ASSERT_TRUE(unaccelerated.converged);
  EXPECT_LT(largest_distance(unaccelerated.positions, cold.positions), 1e-5);  // the same minimum
  EXPECT_LT(cold.outer_iterations, unaccelerated.outer_iterations);

  std::printf("  beam %zu vertices, %zu tets, %zu constraints; line off the curve: max %.2f mm, "
              "middle %.3f mm\n",
              mesh.vertices.size(), mesh.tets.size(), constraints.size(), 1e3 * line_error, 1e3 * middle_error);
  std::printf("  25 deg from rest: %d outer iterations, %.1f ms (%.1f ms each), energy %.3f J; "
              "without Anderson %d outer iterations, %.1f ms\n",
              cold.outer_iterations, cold.milliseconds, cold.milliseconds / cold.outer_iterations,
              solver.energy(cold.positions, constraints).total,
              unaccelerated.outer_iterations, unaccelerated.milliseconds);
  for (double step_deg : {1.0, 3.0}) {
    const auto next = stick_frame(mesh, ArcBend{kBeam.x(), (25.0 + step_deg) * M_PI / 180.0});
    const SolveResult warm = solver.solve(next, cold.positions);
    const SolveResult fresh = solver.solve(next);
    const SolveResult warm_plain = solver.solve(next, cold.positions, plain);
    ASSERT_TRUE(warm.converged && fresh.converged && warm_plain.converged);
    std::printf("  next frame +%.0f deg: warm %d outer iterations %.1f ms (without Anderson %d, %.1f ms); "
                "from rest %d, %.1f ms\n",
                step_deg, warm.outer_iterations, warm.milliseconds, warm_plain.outer_iterations,
                warm_plain.milliseconds, fresh.outer_iterations, fresh.milliseconds);
    EXPECT_LT(warm.outer_iterations, fresh.outer_iterations);
    EXPECT_LT(largest_distance(warm.positions, fresh.positions), 1e-5);
  }
}

TEST(FemStickConstraints, OffsetsTheLineAndRejectsBladeVerticesOnIt) {
  StickTargets targets;
  targets.line_vertices = {4, 5};
  targets.line_curve_points = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  targets.line_offset = Vec3(0, 0.015, 0);
  targets.blade_vertices = {9};
  targets.blade_targets = {Vec3(2, 0, 0)};
  StickConstraintWeights weights;
  weights.line = 7.0;
  weights.blade = 0.5;
  const auto constraints = make_stick_constraints(targets, weights);
  ASSERT_EQ(constraints.size(), 3u);
  EXPECT_EQ(constraints[1].vertex, 5);
  EXPECT_TRUE(constraints[1].target.isApprox(Vec3(1, 0.015, 0)));
  EXPECT_EQ(constraints[1].weight, 7.0);
  EXPECT_EQ(constraints[2].vertex, 9);
  EXPECT_EQ(constraints[2].weight, 0.5);

  targets.blade_vertices = {5};
  EXPECT_THROW(make_stick_constraints(targets), FemError);
  targets.blade_vertices = {9};
  targets.line_curve_points.pop_back();
  EXPECT_THROW(make_stick_constraints(targets), FemError);
}

}  // namespace
}  // namespace sb::fem
