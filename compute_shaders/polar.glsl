// The polar factor of a 3x3 in double, as geometry/rigid_fit.cpp's polar_rotation computes it
// where it does not take the SVD: shared by the kernels that fit rotations.
#ifndef SB_POLAR_GLSL
#define SB_POLAR_GLSL

double frobenius(dmat3 m) { return sqrt(dot(m[0], m[0]) + dot(m[1], m[1]) + dot(m[2], m[2])); }

// By cofactors, as Eigen inverts a 3x3.
dmat3 inverse_of(dmat3 m, double det) {
  return transpose(dmat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]))) / det;
}

// geometry/rigid_fit.cpp's polar_rotation: Newton's iteration with Higham's scaling. False
// where it takes the SVD there (det(m) not clearly positive, or no settling in 20 steps).
bool polar_rotation(dmat3 m, out dmat3 rotation) {
  rotation = dmat3(1.0lf);
  const double norm = frobenius(m);
  if (!(dot(m[0], cross(m[1], m[2])) > 1e-12lf * norm * norm * norm)) return false;
  dmat3 x = m;
  for (int step = 0; step < 20; ++step) {
    const dmat3 inverse_t = transpose(inverse_of(x, dot(x[0], cross(x[1], x[2]))));
    const double g = sqrt(frobenius(inverse_t) / frobenius(x));
    const dmat3 next = 0.5lf * (g * x + inverse_t / g);
    const double change = frobenius(next - x);
    x = next;
    if (isnan(change) || isinf(change)) return false;
    if (change <= 1e-14lf) {
      rotation = x;
      return true;
    }
  }
  return false;
}

#endif
