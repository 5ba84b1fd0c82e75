#include "fem_gpu/synthetic_frames.h"

#include "synth/stick_motion.h"

namespace sb::fem {

std::vector<PositionConstraint> synthetic_stick_frame(const StickTemplate& stick, double angle_ac_rad,
                                                      const StickConstraintWeights& weights) {
  const TemplateLabels& labels = stick.labels;
  const std::vector<Vec3> bent =
      synth::bend_stick(stick.volume.vertices, labels, synth::shot_preset("slapshot"), angle_ac_rad);
  StickTargets targets;
  targets.line_offset = labels.constraint_offset * labels.constraint_normal;
  targets.line_vertices = labels.constraint_strip;
  for (std::int32_t v : targets.line_vertices) targets.line_curve_points.push_back(bent[v] - targets.line_offset);
  targets.blade_vertices = labels.blade_vertices;
  for (std::int32_t v : targets.blade_vertices) targets.blade_targets.push_back(bent[v]);
  return make_stick_constraints(targets, weights);
}

}  // namespace sb::fem
