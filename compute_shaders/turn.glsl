// Shared by the shaders that swing an axis onto another (shaft_offsets.comp, bend_search_fit.comp).
// Eigen's Quaternion::FromTwoVectors(a, b) as a matrix (toRotationMatrix's expressions); false
// near half a turn, where Eigen takes an SVD for the axis.
bool turn_between(dvec3 a, dvec3 b, out dmat3 turn) {
  turn = dmat3(1.0lf);
  const dvec3 v0 = a / length(a), v1 = b / length(b);
  const double c = dot(v1, v0);
  if (c < -1.0lf + 1e-12lf) return false;  // NumTraits<double>::dummy_precision()
  const double s = sqrt((1.0lf + c) * 2.0lf);
  const dvec3 q = cross(v0, v1) * (1.0lf / s);
  const double w = s * 0.5lf;
  const double tx = 2.0lf * q.x, ty = 2.0lf * q.y, tz = 2.0lf * q.z;
  const double twx = tx * w, twy = ty * w, twz = tz * w;
  const double txx = tx * q.x, txy = ty * q.x, txz = tz * q.x;
  const double tyy = ty * q.y, tyz = tz * q.y, tzz = tz * q.z;
  turn[0] = dvec3(1.0lf - (tyy + tzz), txy + twz, txz - twy);
  turn[1] = dvec3(txy - twz, 1.0lf - (txx + tzz), tyz + twx);
  turn[2] = dvec3(txz + twy, tyz - twx, 1.0lf - (txx + tyy));
  return true;
}
