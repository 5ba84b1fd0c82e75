// Nearest template vertex per point: the GPU brute force against the CPU k-d tree.
//
// Tolerance: indices must agree, except where the two nearest vertices are (nearly) tied: the
// GPU computes in float, the CPU in double. Wherever they differ, and for every squared
// distance, |d2_gpu - d2_cpu| <= 1e-7 m^2 + 1e-5 * d2_cpu, and the GPU's vertex must be as near
// as the CPU's by the same measure (evaluated in double). Float rounding of coordinates of about
// 1 m is 6e-8 m, which moves a squared distance of (1 cm)^2 by about 1e-9 m^2: well inside.
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "reconstruction/nearest_vertex.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using NearestVertexGpu = gpu::testing::GpuTest;
using NearestVertexTransfers = gpu::testing::GpuTransferTest;

bool close(double a, double b) { return std::abs(a - b) <= 1e-7 + 1e-5 * std::abs(b); }

// A stick-sized box of template vertices and a cloud around them, some points far off.
struct Scene {
  std::vector<Vec3> vertices;
  std::vector<Vec3> points;
};

Scene random_scene(std::size_t vertex_count, std::size_t point_count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-0.75, 0.75), y(-0.015, 0.015), z(-0.01, 0.01);
  std::normal_distribution<double> noise(0.0, 0.005);
  Scene s;
  for (std::size_t i = 0; i < vertex_count; ++i) s.vertices.emplace_back(x(rng), y(rng), z(rng));
  std::uniform_int_distribution<std::size_t> pick(0, vertex_count - 1);
  for (std::size_t i = 0; i < point_count; ++i) {
    if (i % 10 == 0) {
      s.points.emplace_back(x(rng), 10 * y(rng), 10 * z(rng));
    } else {
      s.points.push_back(s.vertices[pick(rng)] + Vec3(noise(rng), noise(rng), noise(rng)));
    }
  }
  return s;
}

void expect_parity(const Scene& s, const NearestVertexResult& cpu, const NearestVertexResult& gpu) {
  ASSERT_EQ(cpu.nearest.size(), s.points.size());
  ASSERT_EQ(gpu.nearest.size(), s.points.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const NearestVertex& c = cpu.nearest[i];
    const NearestVertex& g = gpu.nearest[i];
    ASSERT_TRUE(close(g.squared_distance, c.squared_distance)) << "point " << i << ": gpu " << g.squared_distance << " cpu " << c.squared_distance;
    if (g.index == c.index) continue;
    ++differing;
    ASSERT_GE(g.index, 0);
    const double gpu_vertex_d2 = (s.points[i] - s.vertices[static_cast<std::size_t>(g.index)]).squaredNorm();
    EXPECT_TRUE(close(gpu_vertex_d2, c.squared_distance)) << "point " << i << ": gpu vertex " << g.index << " is no tie";
  }
  EXPECT_LE(differing, s.points.size() / 1000) << "ties should be rare on random data";
}

TEST_P(NearestVertexTransfers, MatchesKdTree) {
  const Scene s = random_scene(2200, 10'000, 3);
  CpuNearestVertex cpu;
  GpuNearestVertex gpu(context());
  const NearestVertexResult c = cpu.run(s.points, s.vertices);
  gpu.run(s.points, s.vertices);  // warm-up: first-dispatch costs stay out of the timing
  const NearestVertexResult g = gpu.run(s.points, s.vertices);
  expect_parity(s, c, g);
  if (context().device().timestamps) {
    EXPECT_TRUE(g.gpu_ms.has_value());
  }
  std::cout << "nearest vertex, " << s.points.size() << " points x " << s.vertices.size() << " vertices on "
            << context().device_name() << (GetParam() ? " (staging)" : "") << ": GPU " << g.gpu_ms.value_or(-1.0)
            << " ms dispatch (" << g.wall_ms << " ms with transfers), CPU k-d tree " << c.wall_ms << " ms\n";
}

TEST_F(NearestVertexGpu, ReusesBuffersAcrossSizes) {
  CpuNearestVertex cpu;
  GpuNearestVertex gpu(context(), {.workgroup_size = 32});
  for (const auto& [v, p] : {std::pair<std::size_t, std::size_t>{31, 7}, {500, 3001}, {33, 65}}) {
    const Scene s = random_scene(v, p, static_cast<unsigned>(v + p));
    expect_parity(s, cpu.run(s.points, s.vertices), gpu.run(s.points, s.vertices));
  }
}

TEST_F(NearestVertexGpu, TiesGoToTheSmallestIndex) {
  const std::vector<Vec3> vertices = {{1, 0, 0}, {0, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
  const std::vector<Vec3> points = {{0.9, 0, 0}, {0, 0, 0}, {-2, 0, 0}, {0.5, 0, 0}};
  GpuNearestVertex gpu(context(), {.workgroup_size = 2});  // the duplicate lies in another tile
  const NearestVertexResult g = gpu.run(points, vertices);
  EXPECT_EQ(g.nearest[0].index, 0);
  EXPECT_EQ(g.nearest[1].index, 1);
  EXPECT_EQ(g.nearest[2].index, 3);
  EXPECT_EQ(g.nearest[3].index, 0);  // 0.5 is exactly between vertices 1 and 0 (and 2)
  EXPECT_EQ(g.nearest[3].squared_distance, 0.25f);
}

TEST_F(NearestVertexGpu, HandlesEmptyInputs) {
  CpuNearestVertex cpu;
  GpuNearestVertex gpu(context());
  const std::vector<Vec3> points = {{0, 0, 0}, {1, 2, 3}};
  for (NearestVertexStage* stage : {static_cast<NearestVertexStage*>(&cpu), static_cast<NearestVertexStage*>(&gpu)}) {
    EXPECT_TRUE(stage->run({}, points).nearest.empty());
    const NearestVertexResult none = stage->run(points, {});
    ASSERT_EQ(none.nearest.size(), 2u);
    for (const NearestVertex& n : none.nearest) {
      EXPECT_EQ(n.index, -1);
      EXPECT_TRUE(std::isinf(n.squared_distance));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(NearestVertex, NearestVertexTransfers, ::testing::Bool(), gpu::testing::transfer_name);

}  // namespace
}  // namespace sb
