// The shaft offsets on the device (GpuShaftOffsets) against their CPU reference (swing_rotations,
// then deformed_offsets) on the same bent, posed template, within parity::kShaftOffsets; the
// constraint line's offsets as read back after a submission; and what the stage refuses.
#include "pipeline/shaft_offsets_gpu.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "pipeline/parity.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"
#include "synth/stick_motion.h"

namespace sb {
namespace {

using ShaftOffsetsGpu = gpu::testing::GpuTest;

// The procedural template bent `ac_deg` between its marker frames A and C, in front of the camera.
std::vector<Vec3> bent_in_view(double ac_deg) {
  const StickTemplate& stick = testing::procedural_template();
  const std::vector<Vec3> bent =
      synth::bend_stick(stick.surface.vertices, stick.labels, synth::shot_preset("slapshot"), ac_deg * M_PI / 180);
  std::vector<Vec3> out;
  const RigidPose pose = testing::viewing_pose(stick.labels);
  for (const Vec3& x : bent) out.push_back(pose.apply(x));
  return out;
}

// The bend step pulls only the line vertices from the curve's butt-most slice on: above it the
// curve is its end tangent carried on, which the stiff line would force on the unloaded butt.
// Toward the blade, past s_max, they keep their targets. Where the curve spans less than
// kButtFreeCurveShare of the line, every one is kept: its continuation is then most of the line.
TEST(StickTargets, PullTheLineFromTheButtMostSliceOn) {
  const StickTemplate& stick = testing::procedural_template();
  const AxialFrame frame = axial_frame(stick);
  const std::vector<std::int32_t>& line = stick.labels.constraint_line;
  const std::vector<Vec3> offsets(stick.surface.vertices.size(), Vec3::Zero());
  const std::vector<std::int32_t> blade = blade_constraint_vertices(stick.labels, stick.surface.vertices.size());
  double lo = 1e9, hi = -1e9;
  for (const std::int32_t v : line) {
    lo = std::min(lo, frame.s[static_cast<std::size_t>(v)]);
    hi = std::max(hi, frame.s[static_cast<std::size_t>(v)]);
  }
  ShaftCurve curve;
  curve.c[1] = Vec3(0, 0, 1);
  curve.s_min = lo + 0.25 * (hi - lo);
  curve.s_max = lo + 0.9 * (hi - lo);
  const fem::StickTargets targets = stick_targets(curve, frame, offsets, line, blade, stick.surface.vertices);
  std::size_t reached = 0, past_s_max = 0;
  for (const std::int32_t v : line) {
    const double s = frame.s[static_cast<std::size_t>(v)];
    reached += s >= curve.s_min;
    past_s_max += s > curve.s_max;
  }
  ASSERT_GT(past_s_max, 0u);
  EXPECT_LT(targets.line_vertices.size(), line.size());
  EXPECT_EQ(targets.line_vertices.size(), reached);
  for (std::size_t k = 0; k < targets.line_vertices.size(); ++k) {
    const double s = frame.s[static_cast<std::size_t>(targets.line_vertices[k])];
    EXPECT_GE(s, curve.s_min);
    EXPECT_LT((targets.line_curve_points[k] - curve.at(s)).norm(), 1e-12);
  }
  EXPECT_EQ(targets.blade_vertices.size(), blade.size());

  curve.s_min = lo + 0.5 * (hi - lo);  // a curve over 0.4 of the line
  EXPECT_EQ(stick_targets(curve, frame, offsets, line, blade, stick.surface.vertices).line_vertices.size(), line.size());
}

TEST_F(ShaftOffsetsGpu, MatchTheReferenceOnABentStick) {
  const StickTemplate& stick = testing::procedural_template();
  const AxialFrame frame = axial_frame(stick);
  const ShaftAxis axis = testing::shaft_axis(stick.labels);
  GpuShaftOffsets gpu(context(), stick.volume, frame, axis.direction, stick.labels.constraint_line,
                      stick.labels.blade_vertices);
  for (const double ac_deg : {0.0, 6.0, 14.0}) {
    const std::vector<Vec3> shape = bent_in_view(ac_deg);
    const std::vector<Vec3> cpu = deformed_offsets(frame, swing_rotations(stick.volume, shape, axis.direction, stick.labels.blade_vertices));
    const std::optional<std::vector<Vec3>> device = gpu.run(shape);
    ASSERT_TRUE(device.has_value()) << ac_deg << " degrees: the device left offsets to the host";
    ASSERT_EQ(device->size(), cpu.size());
    double worst_mm = 0, largest_mm = 0;
    std::size_t outside = 0;
    for (std::size_t v = 0; v < cpu.size(); ++v) {
      const double mm = 1000 * ((*device)[v] - cpu[v]).norm();
      worst_mm = std::max(worst_mm, mm);
      largest_mm = std::max(largest_mm, 1000 * cpu[v].norm());
      outside += parity::kShaftOffsets.within(0, mm) ? 0 : 1;
    }
    std::cout << ac_deg << " degrees: largest difference " << worst_mm << " mm on offsets up to " << largest_mm << " mm\n";
    EXPECT_EQ(outside, 0u) << ac_deg << " degrees, worst " << worst_mm << " mm";
    EXPECT_GT(largest_mm, 5.0);  // offsets of a shaft's section, not zeros

    // The line's offsets, as the batch read them back: the same numbers, zero off the line.
    const std::optional<std::vector<Vec3>> line = gpu.line_offsets();
    ASSERT_TRUE(line.has_value());
    std::vector<bool> on_line(cpu.size(), false);
    for (const std::int32_t v : stick.labels.constraint_line) on_line[static_cast<std::size_t>(v)] = true;
    for (std::size_t v = 0; v < cpu.size(); ++v) EXPECT_EQ((*line)[v], on_line[v] ? (*device)[v] : Vec3::Zero()) << v;
  }
}

TEST_F(ShaftOffsetsGpu, RefusesAFrameOfAnotherMeshAndAnotherShape) {
  const StickTemplate& stick = testing::procedural_template();
  const AxialFrame frame = axial_frame(stick);
  const ShaftAxis axis = testing::shaft_axis(stick.labels);
  AxialFrame longer = frame;
  longer.s.resize(stick.volume.vertices.size() + 1, 0.0);
  longer.rest_offset.resize(longer.s.size(), Vec3::Zero());
  const std::vector<std::int32_t>& blade = stick.labels.blade_vertices;
  EXPECT_THROW(GpuShaftOffsets(context(), stick.volume, longer, axis.direction, stick.labels.constraint_line, blade),
               std::invalid_argument);
  EXPECT_THROW(GpuShaftOffsets(context(), stick.volume, frame, axis.direction, {-1}, blade), std::invalid_argument);
  EXPECT_THROW(GpuShaftOffsets(context(), stick.volume, frame, axis.direction, stick.labels.constraint_line, {0, 1}),
               std::invalid_argument);
  GpuShaftOffsets gpu(context(), stick.volume, frame, axis.direction, stick.labels.constraint_line,
                      stick.labels.blade_vertices);
  EXPECT_THROW(gpu.run(std::vector<Vec3>(3, Vec3::Zero())), std::invalid_argument);
}

}  // namespace
}  // namespace sb
