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

// The listed pairs alone: a move of a subset (the blade) read through points that moved otherwise.
TEST(RigidFit, OfListedIndicesFitsThosePairsAlone) {
  RigidPose truth;
  truth.rotation = Eigen::AngleAxisd(-0.4, Vec3(0, 1, 2).normalized()).toRotationMatrix();
  truth.translation = Vec3(1, 0.5, -0.2);
  const std::vector<Vec3> from = sample_points();
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.push_back(truth.apply(p));
  to[0] += Vec3(0.5, 0.5, 0.5);  // moved otherwise, and not listed
  const RigidPose fit = sb::fit_rigid(from, to, {1, 2, 3, 4, 5});
  EXPECT_LT((fit.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((fit.translation - truth.translation).norm(), 1e-12);
  EXPECT_GT((sb::fit_rigid(from, to).rotation - truth.rotation).norm(), 1e-3);
}

TEST(RigidFit, WithAGivenRotationTheCentroidGoesOntoTheCentroid) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(1.1, Vec3(1, 0, 1).normalized()).toRotationMatrix();
  const std::vector<Vec3> from = sample_points();
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.push_back(Vec3(p.y(), p.x() + 2, p.z() * 0.5));
  const RigidPose pose = sb::with_rotation(r, from, to);
  EXPECT_TRUE(pose.rotation.isApprox(r));
  Vec3 moved = Vec3::Zero(), target = Vec3::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) moved += pose.apply(from[i]), target += to[i];
  EXPECT_LT((moved - target).norm(), 1e-12);
  EXPECT_TRUE(sb::with_rotation(r, {}, {}).translation.isZero());
}

// The swing onto `pointing` keeps the roll about the axis: the result sends the axis onto
// `pointing`, and a direction across the axis turns as the roll sends it, then swung.
TEST(RigidFit, WithAxisOntoKeepsTheRollAndPointsTheAxis) {
  const Vec3 axis = Vec3(0, 0, 1);
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(0.6, axis).toRotationMatrix();
  const Vec3 pointing = Vec3(0.1, -0.2, 1).normalized();
  const Eigen::Matrix3d r = sb::with_axis_onto(roll, axis, pointing);
  EXPECT_LT((r * axis - pointing).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  const Eigen::Matrix3d swing = Eigen::Quaterniond::FromTwoVectors(axis, pointing).toRotationMatrix();
  EXPECT_LT((r - swing * roll).norm(), 1e-12);
  EXPECT_LT((sb::with_axis_onto(roll, axis, axis) - roll).norm(), 1e-12);
}

}  // namespace
