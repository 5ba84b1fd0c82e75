// The GPU bend solver (GpuCorotationalSolver) against the CPU reference on the same constrained
// problems: a beam and the real (procedural) stick template; warm starts, one submission a
// solve, determinism and the input checks. Meshes are small so that lavapipe runs each test in seconds.
#include "fem_gpu/box_mesh.h"
#include "fem_gpu/corotational_gpu.h"
#include "fem_gpu/stick_constraints.h"
#include "fem_gpu/synthetic_frames.h"
#include "compute_shaders/fem.h"
#include "runtime/batch.h"
#include "runtime/buffer.h"
#include "runtime/context.h"
#include "fem_test_helpers.h"
#include "geometry/stats.h"
#include "pipeline/parity.h"
#include "runtime_gpu_test.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>

namespace sb::fem {
namespace {

using test::ArcBend;
using test::near;
using test::vertices_where;

// GPU against CPU, vertex by vertex (m).
constexpr double kMaxDifference = 1e-3 * parity::kFemPositions.absolute;

// A CPU reference converged well past the GPU's tolerance, so the difference is the GPU's.
SolveResult cpu_reference(const TetMesh& mesh, std::span<const PositionConstraint> constraints,
                          std::span<const Vec3> warm_start = {}) {
  SolveOptions options;
  options.tolerance_m = 1e-8;
  SolveResult result = CorotationalSolver(mesh, Material{}).solve(constraints, warm_start, options);
  EXPECT_TRUE(result.converged) << result.message;
  return result;
}

// A 0.6 m beam like DESIGN's (30 x 20 mm), the +y face (a strip of three lines) pulled onto
// an arc bent toward +z, the last 5 cm of the -y face as the blade stand-in. A strip, not one
// line: with one line the roll about it is resisted by the blade alone, and block-Jacobi PCG in
// float stalls millimetres away (fem_gpu/README.md).
struct BeamProblem {
  static constexpr double kLength = 0.6;
  TetMesh mesh = make_box_tet_mesh(Vec3(kLength, 0.030, 0.020), {30, 3, 2});

  std::vector<PositionConstraint> frame(double angle_deg) const {
    const ArcBend bend{kLength, angle_deg * std::numbers::pi / 180.0};
    StickTargets targets;
    targets.line_offset = Vec3(0.0, 0.015, 0.0);
    targets.line_vertices = vertices_where(mesh, [](const Vec3& p) { return near(p.y(), 0.015); });
    for (std::int32_t v : targets.line_vertices) targets.line_curve_points.push_back(bend(mesh.vertices[v]) - targets.line_offset);
    targets.blade_vertices = vertices_where(mesh, [](const Vec3& p) { return near(p.y(), -0.015) && p.x() >= 0.55; });
    for (std::int32_t v : targets.blade_vertices) targets.blade_targets.push_back(bend(mesh.vertices[v]));
    return make_stick_constraints(targets);
  }
};

// The procedural stick through the real template pipeline (remesh, TetGen, labels), coarser than
// the production 2,200 vertices to keep lavapipe fast; frames from synthetic_stick_frame.
struct StickProblem {
  StickTemplate stick;

  static const StickProblem& get() {
    static const StickProblem problem = [] {
      TemplateOptions options;
      options.remesh.target_vertices = 700;
      return StickProblem{build_template(make_procedural_stick({}), options).stick};
    }();
    return problem;
  }

  std::vector<PositionConstraint> frame(double angle_ac_deg, const StickConstraintWeights& weights = {}) const {
    return synthetic_stick_frame(stick, angle_ac_deg * std::numbers::pi / 180.0, weights);
  }
};

void print(const char* what, const TetMesh& mesh, const SolveResult& gpu, double difference) {
  std::printf("  %s: %zu vertices, %zu tets: %d submissions, %d iterations, %.0f ms (GPU %.0f ms), residual %.2g, "
              "max |gpu - cpu| %.4f mm\n",
              what, mesh.vertices.size(), mesh.tets.size(), gpu.outer_iterations,
              gpu.linear_iterations, gpu.milliseconds, gpu.gpu_milliseconds.value_or(0.0), gpu.relative_residual,
              1e3 * difference);
}

class FemGpu : public gpu::testing::GpuTest {};

TEST_F(FemGpu, PcgMatchesCpuOnABentBeamFromRest) {
  const BeamProblem beam;
  const auto constraints = beam.frame(20.0);
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{});
  const SolveResult result = gpu.solve(constraints);
  // From rest the float residual stays above the relative tolerance (1e-3 measured); the step
  // test ends the solve once the shape stops moving.
  EXPECT_TRUE(result.converged) << result.message;
  const double difference = largest_distance(result.positions, cpu_reference(beam.mesh, constraints).positions);
  print("beam 20 deg from rest", beam.mesh, result, difference);
  EXPECT_LE(difference, kMaxDifference);
}

// What the pipeline does: the next frame from the previous one (here the CPU's, so that both
// solvers start from the same shape).
TEST_F(FemGpu, MatchesCpuOnABentBeamFromThePreviousFrame) {
  const BeamProblem beam;
  const std::vector<Vec3> previous = cpu_reference(beam.mesh, beam.frame(20.0)).positions;
  const auto next = beam.frame(21.0);
  const SolveResult cpu = cpu_reference(beam.mesh, next);
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{});
  const SolveResult result = gpu.solve(next, previous);
  EXPECT_TRUE(result.converged) << result.message;
  const double difference = largest_distance(result.positions, cpu.positions);
  print("beam 20 -> 21 deg", beam.mesh, result, difference);
  std::printf("    (the frame step itself moves vertices by up to %.2f mm)\n", 1e3 * largest_distance(previous, cpu.positions));
  EXPECT_LE(difference, kMaxDifference);
}

// The CPU's solution is a fixed point of the GPU iteration on the real template: the GPU
// evaluates the same energy gradient (rotations, forces, constraints) to float precision, so
// iterating from there (tolerance 0: every iteration runs) does not walk away from it.
TEST_F(FemGpu, TheCpuSolutionOnTheStickTemplateIsAGpuFixedPoint) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const auto constraints = stick.frame(20.0);
  const SolveResult cpu = cpu_reference(mesh, constraints);
  GpuSolveOptions o;
  o.max_iterations = 300;
  o.tolerance = 0.0;
  o.step_tolerance_m = 0.0;
  GpuCorotationalSolver gpu(context(), mesh, Material{}, o);
  const SolveResult result = gpu.solve(constraints, cpu.positions);
  const double difference = largest_distance(result.positions, cpu.positions);
  print("stick 20 deg A-C from the CPU's solution", mesh, result, difference);
  EXPECT_EQ(result.linear_iterations, 300);
  // The float residual's floor there (1e-4 measured): above the default tolerance (5e-5), which
  // the pipeline's larger loads reach and where this frame's solves end on the step test.
  EXPECT_LT(result.relative_residual, 2e-4);
  EXPECT_LE(difference, 0.1 * kMaxDifference);
}

// With the blade held 100x more firmly than by default (1e4 N/m per vertex, still a tenth of
// the strip's), the blade's soft modes are gone and the GPU lands on the CPU's shape.
TEST_F(FemGpu, MatchesCpuOnTheStickTemplateWithAFirmerBlade) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  StickConstraintWeights weights;
  weights.blade = 1e4;
  const std::vector<Vec3> previous = cpu_reference(mesh, stick.frame(20.0, weights)).positions;
  const auto next = stick.frame(21.0, weights);
  GpuCorotationalSolver gpu(context(), mesh, Material{});
  const SolveResult result = gpu.solve(next, previous);
  EXPECT_TRUE(result.converged) << result.message;
  const double difference = largest_distance(result.positions, cpu_reference(mesh, next).positions);
  print("stick 20 -> 21 deg A-C, blade 1e4 N/m", mesh, result, difference);
  EXPECT_LE(difference, kMaxDifference);
}

// With the default blade weight (1e2 N/m) the blade is nearly free to swing about the hosel;
// block-Jacobi PCG alone stalled 1.6 mm off at the blade's toe after 10,000 iterations. PCG's
// coarse level (rigid modes of vertex aggregates) reaches those modes.
TEST_F(FemGpu, PcgMatchesCpuOnTheStickTemplateFromThePreviousFrame) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const std::vector<Vec3> previous = cpu_reference(mesh, stick.frame(20.0)).positions;
  const auto next = stick.frame(21.0);
  const std::vector<Vec3> expected = cpu_reference(mesh, next).positions;
  GpuCorotationalSolver gpu(context(), mesh, Material{});
  ASSERT_GT(gpu.options().coarse_aggregates, 0);
  const SolveResult result = gpu.solve(next, previous);
  EXPECT_TRUE(result.converged) << result.message;
  const double difference = largest_distance(result.positions, expected);
  print("stick 20 -> 21 deg A-C", mesh, result, difference);
  EXPECT_LE(difference, kMaxDifference);
  // The coarse level is what does it: block Jacobi alone, given 4x the iterations, is still off.
  GpuSolveOptions jacobi;
  jacobi.coarse_aggregates = 0;
  jacobi.tolerance = 0.0;
  jacobi.step_tolerance_m = 0.0;
  jacobi.max_iterations = 4 * result.linear_iterations;
  gpu.set_options(jacobi);
  const SolveResult alone = gpu.solve(next, previous);
  const double alone_difference = largest_distance(alone.positions, expected);
  print("same, block Jacobi alone", mesh, alone, alone_difference);
  EXPECT_GT(alone_difference, kMaxDifference);
}

TEST_F(FemGpu, WarmStartFromThePreviousFrameTakesFewerIterations) {
  const BeamProblem beam;
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{});
  const SolveResult previous = gpu.solve(beam.frame(20.0));
  ASSERT_TRUE(previous.converged) << previous.message;
  const auto next = beam.frame(21.0);
  const SolveResult warm = gpu.solve(next, previous.positions);
  const SolveResult cold = gpu.solve(next);
  ASSERT_TRUE(warm.converged && cold.converged) << warm.message << "; " << cold.message;
  std::printf("  pcg, next frame +1 deg: warm %d iterations %.0f ms, from rest %d iterations %.0f ms\n",
              warm.linear_iterations, warm.milliseconds, cold.linear_iterations, cold.milliseconds);
  EXPECT_LT(warm.linear_iterations, cold.linear_iterations);
  EXPECT_LE(largest_distance(warm.positions, cpu_reference(beam.mesh, next).positions), kMaxDifference);
}

// A small bend (the start and end of a shot): the load |W (t - X)| is small, so the float
// residual's absolute floor keeps the relative residual above the tolerance and, before the step
// test, the solve ran to the iteration cap (1,500 on the 2,228-vertex template, ~7 s on lavapipe).
TEST_F(FemGpu, SmallBendEndsOnTheStepTestNearTheCpu) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const std::vector<Vec3> previous = cpu_reference(mesh, stick.frame(0.3)).positions;
  const auto next = stick.frame(0.6);
  GpuSolveOptions o;
  o.max_iterations = 1500;
  GpuCorotationalSolver gpu(context(), mesh, Material{}, o);
  const SolveResult result = gpu.solve(next, previous);
  const double difference = largest_distance(result.positions, cpu_reference(mesh, next, previous).positions);
  print("stick 0.3 -> 0.6 deg A-C", mesh, result, difference);
  EXPECT_TRUE(result.converged) << result.message;
  EXPECT_NE(result.message.find("steps under"), std::string::npos) << result.message;
  EXPECT_LT(result.linear_iterations, 300);
  EXPECT_LE(difference, kMaxDifference);
}

TEST_F(FemGpu, TheSameSolveGivesTheSameBits) {
  const BeamProblem beam;
  GpuSolveOptions o;
  o.max_iterations = 150;  // bits, not convergence
  o.iterations_per_submit = 64;  // three submissions a solve: the state carries across them
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{}, o);
  const std::vector<Vec3> previous = cpu_reference(beam.mesh, beam.frame(20.0)).positions;
  const auto next = beam.frame(21.0);
  gpu.solve(beam.frame(25.0), previous);  // another solve first: nothing of it may carry over
  const SolveResult a = gpu.solve(next, previous);
  const SolveResult b = gpu.solve(next, previous);
  EXPECT_GT(a.linear_iterations, 0);
  EXPECT_EQ(a.linear_iterations, b.linear_iterations);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  std::size_t different = 0;
  for (std::size_t v = 0; v < a.positions.size(); ++v) different += a.positions[v] == b.positions[v] ? 0 : 1;
  EXPECT_EQ(different, 0u) << "of " << a.positions.size() << " vertices";
  EXPECT_GT(largest_distance(a.positions, previous), 1e-3);  // it did move
}

// The whole solve on the device: a warm frame that converges within one submission's
// iterations is one queue submission and one wait (counted by the context, which the counters
// test checks against a layer around the queue), and what comes back is the state and the shape.
TEST_F(FemGpu, AWarmSolveIsOneSubmission) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const std::vector<Vec3> previous = cpu_reference(mesh, stick.frame(20.0)).positions;
  GpuCorotationalSolver gpu(context(), mesh, Material{});
  const gpu::GpuCounters before = context().counters();
  const SolveResult result = gpu.solve(stick.frame(21.0), previous);
  const gpu::GpuCounters used = context().counters() - before;
  ASSERT_TRUE(result.converged) << result.message;
  ASSERT_LE(result.linear_iterations, gpu.options().iterations_per_submit);
  std::printf("  one warm solve: %d iterations, %llu submissions, %llu waits, %llu dispatches, %llu bytes up, %llu down\n",
              result.linear_iterations, static_cast<unsigned long long>(used.submissions),
              static_cast<unsigned long long>(used.waits), static_cast<unsigned long long>(used.dispatches),
              static_cast<unsigned long long>(used.bytes_up), static_cast<unsigned long long>(used.bytes_down));
  EXPECT_EQ(used.submissions, 1u);
  EXPECT_EQ(used.waits, 1u);
  EXPECT_EQ(result.outer_iterations, 1);
  EXPECT_EQ(used.bytes_down, 16 * mesh.vertices.size() + 4 * FEM_STATE_WORDS);
}

// A stage after the solve in its submissions (SolveFollower): it reads the shape the device
// reached, which after the last submission is the solve's result to the bit (x_ref + u summed
// in double on both sides), and it adds no submission of its own.
struct ShapeReader final : SolveFollower {
  gpu::Context& context;
  gpu::Buffer shape;
  std::vector<double> read;  // dvec4 per vertex, from the last submission
  int recorded = 0, ran_count = 0;
  ShapeReader(gpu::Context& c, std::size_t vertices) : context(c), shape(c, 4 * vertices * sizeof(double)), read(4 * vertices) {}
  gpu::Buffer& solved_positions() override { return shape; }
  void record_after_solve(gpu::Batch& batch) override {
    ++recorded;
    batch.download(shape, read);
  }
  void ran(const gpu::BatchTimings&) override { ++ran_count; }
};

TEST_F(FemGpu, AFollowerReadsTheSolvedShapeInTheSameSubmission) {
  const BeamProblem beam;
  GpuSolveOptions o;
  o.iterations_per_submit = 16;  // several submissions: the follower runs after each, the last counts
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{}, o);
  const std::vector<Vec3> previous = cpu_reference(beam.mesh, beam.frame(20.0)).positions;
  ShapeReader reader(context(), beam.mesh.vertices.size());
  const gpu::GpuCounters before = context().counters();
  const SolveResult followed = gpu.solve_followed(beam.frame(24.0), previous, &reader);
  const gpu::GpuCounters used = context().counters() - before;
  ASSERT_TRUE(followed.converged) << followed.message;
  EXPECT_GT(followed.outer_iterations, 1);
  EXPECT_EQ(used.submissions, static_cast<std::uint64_t>(followed.outer_iterations));
  EXPECT_EQ(reader.recorded, followed.outer_iterations);
  EXPECT_EQ(reader.ran_count, followed.outer_iterations);
  std::size_t different = 0;
  for (std::size_t v = 0; v < followed.positions.size(); ++v)
    for (int k = 0; k < 4; ++k)
      different += reader.read[4 * v + static_cast<std::size_t>(k)] == (k < 3 ? followed.positions[v][k] : 0.0) ? 0 : 1;
  EXPECT_EQ(different, 0u) << "of " << 4 * followed.positions.size() << " numbers";
  // And the follower changes nothing of the solve.
  const SolveResult alone = gpu.solve(beam.frame(24.0), previous);
  EXPECT_EQ(alone.linear_iterations, followed.linear_iterations);
  EXPECT_EQ(alone.positions, followed.positions);
}

// The stick's 20 -> 21 degree frame (warm from the CPU's 20) and the CPU's answer, turned and
// moved as a whole by `degrees` about a fixed skew axis.
struct TurnedFrame {
  std::vector<PositionConstraint> constraints;
  std::vector<Vec3> warm_start, expected;
};
TurnedFrame turned_frame(double degrees) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, Vec3(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  const auto moved = [&](const Vec3& x) -> Vec3 { return turn * x + Vec3(0.2, -0.1, 0.4); };
  TurnedFrame f;
  f.constraints = stick.frame(21.0);
  for (PositionConstraint& c : f.constraints) c.target = moved(c.target);
  for (const Vec3& x : cpu_reference(mesh, stick.frame(20.0)).positions) f.warm_start.push_back(moved(x));
  for (const Vec3& x : cpu_reference(mesh, stick.frame(21.0)).positions) f.expected.push_back(moved(x));
  return f;
}

// The coarse level follows a rigid motion without being factored again: the same frame turned
// 30 degrees as a whole (targets and warm start) reuses the factorization, with C^-1 turned
// with each aggregate, and converges as the unturned frame did. A frame that starts from a shape
// bent 8 degrees further than the factorization's is factored again.
TEST_F(FemGpu, TheCoarseLevelFollowsARigidTurnAndIsFactoredAgainForANewBend) {
  const StickProblem& stick = StickProblem::get();
  const TetMesh& mesh = stick.stick.volume;
  const TurnedFrame straight_frame = turned_frame(0.0), turned_by_30 = turned_frame(30.0);
  GpuCorotationalSolver gpu(context(), mesh, Material{});
  const SolveResult straight = gpu.solve(straight_frame.constraints, straight_frame.warm_start);
  ASSERT_TRUE(straight.converged) << straight.message;
  ASSERT_EQ(gpu.coarse_factorizations(), 1);
  const SolveResult turned = gpu.solve(turned_by_30.constraints, turned_by_30.warm_start);
  ASSERT_TRUE(turned.converged) << turned.message;
  const double difference = largest_distance(turned.positions, turned_by_30.expected);
  print("stick 20 -> 21 deg A-C, turned 30 deg, coarse level reused", mesh, turned, difference);
  EXPECT_EQ(gpu.coarse_factorizations(), 1);
  EXPECT_LE(difference, kMaxDifference);
  EXPECT_LE(turned.linear_iterations, straight.linear_iterations + straight.linear_iterations / 4);

  const SolveResult bent = gpu.solve(stick.frame(29.0), cpu_reference(mesh, stick.frame(28.0)).positions);
  EXPECT_TRUE(bent.converged) << bent.message;
  EXPECT_EQ(gpu.coarse_factorizations(), 2);
}

// Each solve's rotations start from its warm start's rigid rotation, and the rotation iteration's
// step is capped: a frame turned far as a whole (a global alignment's first frame is) solves as
// the unturned one does. (The solver before both changes passed this too, at every 5 degrees from
// 90 to 180 about this axis; what it failed was wristshot 2026's first frame through `process`,
// a NaN residual before the first iteration, which either change alone mends.)
TEST_F(FemGpu, AFrameTurnedFarAsAWholeSolvesAsTheUnturnedOne) {
  const TetMesh& mesh = StickProblem::get().stick.volume;
  for (const double degrees : {120.0, 180.0}) {
    const TurnedFrame frame = turned_frame(degrees);
    GpuCorotationalSolver gpu(context(), mesh, Material{});
    const SolveResult result = gpu.solve(frame.constraints, frame.warm_start);
    const double difference = largest_distance(result.positions, frame.expected);
    print(degrees == 120.0 ? "stick 20 -> 21 deg A-C, turned 120 deg" : "same, turned 180 deg", mesh, result, difference);
    EXPECT_TRUE(result.converged) << degrees << " deg: " << result.message;
    EXPECT_LE(difference, kMaxDifference) << degrees << " deg";
  }
}

class FemGpuInput : public gpu::testing::GpuTest {};

// The message a call throws (empty if none, "not a FemError" for anything else).
template <class F>
std::string fem_error_of(F&& call) {
  try {
    call();
  } catch (const FemError& e) {
    return e.what();
  } catch (...) {
    return "not a FemError";
  }
  return {};
}

TEST_F(FemGpuInput, RejectsWhatTheCpuSolverRejectsWithTheSameMessage) {
  const BeamProblem beam;
  CorotationalSolver cpu(beam.mesh, Material{});
  GpuCorotationalSolver gpu(context(), beam.mesh, Material{});
  const auto good = beam.frame(10.0);

  const std::vector<Vec3> too_short(beam.mesh.vertices.size() - 1, Vec3::Zero());
  auto out_of_range = good;
  out_of_range[3].vertex = static_cast<std::int32_t>(beam.mesh.vertices.size());
  auto bad_weight = good;
  bad_weight[0].weight = -1.0;
  // One straight line alone leaves the roll about it free: a singular system.
  const auto line_only = test::clamp(
      beam.mesh, vertices_where(beam.mesh, [](const Vec3& p) { return near(p.y(), 0.015) && near(p.z(), 0.0); }), 1e5);
  const std::vector<NodalForce> bad_force = {{-1, Vec3::UnitZ()}};

  const auto expect_same = [&](const char* what, const std::function<void(CorotationalSolver&)>& on_cpu,
                               const std::function<void(GpuCorotationalSolver&)>& on_gpu) {
    const std::string cpu_message = fem_error_of([&] { on_cpu(cpu); });
    const std::string gpu_message = fem_error_of([&] { on_gpu(gpu); });
    std::printf("  %s: %s\n", what, gpu_message.c_str());
    EXPECT_FALSE(cpu_message.empty()) << what;
    EXPECT_EQ(gpu_message, cpu_message) << what;
  };
  expect_same(
      "warm start of the wrong size", [&](CorotationalSolver& s) { s.solve(good, too_short); },
      [&](GpuCorotationalSolver& s) { s.solve(good, too_short); });
  expect_same(
      "vertex out of range", [&](CorotationalSolver& s) { s.solve(out_of_range); },
      [&](GpuCorotationalSolver& s) { s.solve(out_of_range); });
  expect_same(
      "negative weight", [&](CorotationalSolver& s) { s.solve(bad_weight); },
      [&](GpuCorotationalSolver& s) { s.solve(bad_weight); });
  expect_same(
      "line only (singular)", [&](CorotationalSolver& s) { s.solve(line_only); },
      [&](GpuCorotationalSolver& s) { s.solve(line_only); });
  expect_same(
      "bad force", [&](CorotationalSolver& s) { s.solve(good, {}, {}, bad_force); },
      [&](GpuCorotationalSolver& s) { s.solve(good, {}, bad_force); });

  // The solver is still usable after rejecting bad input.
  GpuSolveOptions few;
  few.max_iterations = 20;  // fewer than it needs
  gpu.set_options(few);
  const SolveResult after = gpu.solve(good);
  EXPECT_EQ(after.linear_iterations, 20);
  EXPECT_TRUE(std::isfinite(after.relative_residual));
}

TEST_F(FemGpuInput, RejectsBadMeshesAndOptions) {
  TetMesh inverted = make_box_tet_mesh(Vec3(0.1, 0.03, 0.02), {4, 2, 2});
  std::swap(inverted.tets[3][1], inverted.tets[3][2]);
  const std::string cpu_message = fem_error_of([&] { CorotationalSolver(inverted, Material{}); });
  const std::string gpu_message = fem_error_of([&] { GpuCorotationalSolver(context(), inverted, Material{}); });
  EXPECT_NE(cpu_message.find("inverted tets"), std::string::npos) << cpu_message;
  EXPECT_EQ(gpu_message, cpu_message);

  const TetMesh mesh = make_box_tet_mesh(Vec3(0.1, 0.03, 0.02), {4, 2, 2});
  GpuSolveOptions odd_workgroup;
  odd_workgroup.workgroup_size = 96;
  EXPECT_THROW(GpuCorotationalSolver(context(), mesh, Material{}, odd_workgroup), std::invalid_argument);
  GpuSolveOptions negative;
  negative.max_iterations = -1;
  GpuCorotationalSolver gpu(context(), mesh, Material{});
  EXPECT_THROW(gpu.set_options(negative), std::invalid_argument);
  GpuSolveOptions no_aggregates;
  no_aggregates.coarse_aggregates = -1;
  EXPECT_THROW(gpu.set_options(no_aggregates), std::invalid_argument);
  GpuSolveOptions step;
  step.max_step_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(gpu.set_options(step), std::invalid_argument);
}

}  // namespace
}  // namespace sb::fem
