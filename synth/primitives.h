// Closed meshes of simple shapes for the synthetic rink scene (player, gloves, puck, boards).
#pragma once

#include "geometry/types.h"

namespace sb::synth {

// A box of the given size centred at the origin of `pose` (local axes = the pose's rotation).
TriangleMesh make_box(const Vec3& size, const RigidPose& pose = {});

// A capped cylinder between two points; `segments` around.
TriangleMesh make_cylinder(const Vec3& a, const Vec3& b, double radius, int segments = 24);

// A flat rectangle subdivided into n x n quads (two triangles each), spanning
// centre +- half_u * u_dir +- half_v * v_dir; facing u_dir x v_dir.
TriangleMesh make_panel(const Vec3& centre, const Vec3& u_dir, const Vec3& v_dir, double half_u,
                        double half_v, int n = 8);

// Appends `part` to `mesh` (indices shifted).
void append(TriangleMesh& mesh, const TriangleMesh& part);

}  // namespace sb::synth
