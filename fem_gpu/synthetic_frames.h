// Bend-step input with a known shape, for tests and benchmarks: the stick template bent by the
// synthetic shot's beam model (synth/stick_motion.h, which shares nothing with the FEM), with
// the template's constraint strip and its blade pulled onto that bent shape.
#pragma once

#include "fem_gpu/stick_constraints.h"
#include "stick_template/stick_template.h"

#include <vector>

namespace sb::fem {

// `angle_ac_rad`: the bend between marker frames A and C (the slap-shot preset's beam model).
// The strip, not the single constraint line: one line leaves the roll about it to the blade
// alone, which the GPU solver resolves poorly (fem_gpu/README.md, "GPU solver").
std::vector<PositionConstraint> synthetic_stick_frame(const StickTemplate& stick, double angle_ac_rad,
                                                      const StickConstraintWeights& weights = {});

}  // namespace sb::fem
