// The least-squares rigid fit (Kabsch) that the viewer's deflection colouring and the
// pipeline's bend extrapolation share.
#include "geometry/rigid_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <random>

namespace {

using sb::RigidPose;
using sb::Vec3;

std::vector<Vec3> sample_points() {
  return {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {1, 1, 1}, {-0.5, 0.3, 0.8}};
}

TEST(PolarRotation, IsAProperRotation) {
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d stretch = Vec3(1.2, 0.9, 1.05).asDiagonal();
  EXPECT_TRUE(sb::polar_rotation(q * stretch).isApprox(q, 1e-12));
  // An inverted element (a reflection) still gives det = +1, flipping the weakest direction.
  const Eigen::Matrix3d reflected = q * Vec3(1.2, 0.9, -0.1).asDiagonal();
  const Eigen::Matrix3d r = sb::polar_rotation(reflected);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((r.transpose() * r).isIdentity(1e-12));
  EXPECT_TRUE(r.isApprox(q, 1e-12));
}

// Newton's iteration (det > 0) against the SVD's polar factor on deformation gradients such as
// the bend step's (a rotation times a stretch within 30%, shear included) and on far worse ones
// (stretch 0.01 to 100): the same rotation to 1e-12.
TEST(PolarRotation, AgreesWithTheSvdsPolarFactor) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (const double spread : {0.3, 2.0}) {
    for (int k = 0; k < 500; ++k) {
      const Eigen::Matrix3d q =
          Eigen::AngleAxisd(3 * unit(rng), Vec3(unit(rng), unit(rng), unit(rng)).normalized()).toRotationMatrix();
      Eigen::Matrix3d s;  // symmetric positive definite: exp of a symmetric matrix
      Eigen::Matrix3d a;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a(i, j) = spread * unit(rng);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (a + a.transpose()));
      s = eig.eigenvectors() * eig.eigenvalues().array().exp().matrix().asDiagonal() * eig.eigenvectors().transpose();
      const Eigen::Matrix3d r = sb::polar_rotation(q * s);
      EXPECT_LT((r - q).norm(), 1e-12) << "spread " << spread << ", case " << k;
    }
  }
}

TEST(RigidFit, RecoversAKnownMove) {
  RigidPose truth;
  truth.rotation = Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized()).toRotationMatrix();
  truth.translation = Vec3(0.3, -1.2, 2.0);
  const std::vector<Vec3> from = sample_points();
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.push_back(truth.apply(p));
  const RigidPose fit = sb::fit_rigid(from, to);
  EXPECT_LT((fit.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((fit.translation - truth.translation).norm(), 1e-12);
}

TEST(RigidFit, AMirrorImageGivesARotationNotAReflection) {
  const std::vector<Vec3> from = sample_points();
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.emplace_back(-p.x(), p.y(), p.z());
  const RigidPose fit = sb::fit_rigid(from, to);
  EXPECT_NEAR(fit.rotation.determinant(), 1.0, 1e-12);
}

TEST(RigidFit, TooFewOrMismatchedPairsGiveTheIdentity) {
  const std::vector<Vec3> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_TRUE(sb::fit_rigid(two, {{5, 0, 0}, {6, 0, 0}}).translation.isZero());
  EXPECT_TRUE(sb::fit_rigid(sample_points(), two).rotation.isIdentity());
}

}  // namespace
