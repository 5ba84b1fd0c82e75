// Bend angles as the industry measures them: between marker frames A and B, and A and C.
#pragma once

#include "stick_template/stick_template.h"

namespace sb {

struct BendAngles {
  double ab_deg = 0;
  double ac_deg = 0;
};

// From the template's marker frames placed on (deformed) vertex positions, relative to the
// template's rest shape (see sb::bend_angle).
BendAngles bend_angles(const StickTemplate& stick, const std::vector<Vec3>& positions);

}  // namespace sb
